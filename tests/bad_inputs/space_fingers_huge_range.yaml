# expect: fingers.max | must be an integer <= 
name: s
fingers: {min: 1, max: 1000000000000}
palm:
  bases: {pattern: opposed, radius: 30}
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
