# expect: finger.limits.topologies.RS[1] | a S joint takes no limits
name: s
fingers: 2
palm:
  bases: {pattern: opposed, radius: 30}
finger:
  topologies: [RR, RS]
  axes: [tangential, parallel]
  limits: {R: [-90, 90], topologies: {RS: [[-45, 45], [-10, 10]]}}
primitives: [twist]
