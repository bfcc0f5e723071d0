name: corrupt_net
type: t
duration_s: 5
network: {file: corrupt.net.xml}
ego: {route: [a]}
