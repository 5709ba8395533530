# expect: finger.limits.R | must be [lower, upper] in degrees with lower <= 0 <= upper
name: s
fingers: 2
palm:
  bases: {pattern: opposed, radius: 30}
finger:
  topologies: [RR]
  axes: [tangential, parallel]
  limits: {R: [10, 90]}
primitives: [twist]
