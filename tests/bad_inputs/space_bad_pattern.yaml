# expect: palm.bases.pattern | must be opposed or circle
name: s
fingers: 2
palm:
  bases: {pattern: square, radius: 30}
finger:
  topologies: [RR, UR]
  axes: [tangential, normal, parallel]
  length: 40
  contact: {type: point, radius: 15, height: 60}
object: {reference: [0, 0, 60]}
actuation: all
primitives: [twist, lift]
constraints:
  max_actuators: 6
rank_by: [-primitives_met, n_actuators]
top: 5
