name: missing_net
type: t
duration_s: 5
network: {file: nowhere.net.xml}
ego: {route: [a, b]}
