name: malformed
type: [unclosed
duration_s: 5
