# expect: finger.axes[1] | must be a non-zero 3-vector
name: s
fingers: 2
palm:
  bases: {pattern: opposed, radius: 30}
finger:
  topologies: [RR, UR]
  axes: [tangential, [0, 0, 0], parallel]
  length: 40
  contact: {type: point, radius: 15, height: 60}
object: {reference: [0, 0, 60]}
actuation: all
primitives: [twist, lift]
constraints:
  max_actuators: 6
rank_by: [-primitives_met, n_actuators]
top: 5
