# three_finger_continuous: three_finger with continuous geometry -- for `handsearch search` only.
#   handsearch search search_spaces/three_finger_continuous.yaml --timeout 8h --jobs 2
# Schema: search_spaces/README.md.  As three_finger (six bases, chains of 2-4 joints,
# point or soft contacts, 6 motors), plus: finger lengths anywhere in 30-50, every joint
# axis tilted by up to 15 degrees out of its direction, the contact height in 55-70 and the
# palm radius in 25-40.  `enumerate` refuses this space (it has no finite list of layouts).
# Joint limits: revolute joints (and each rotation of a U joint) turn at most 90 degrees
# either way from the reference, prismatic ones slide 10 mm.  The objectives are the
# primitives met and how far the object twists and lifts within those limits (range_twist
# in degrees, range_lift in mm: t+ - t- of the judge's continuation); so the search has
# something to optimise in the lengths, tilts and placements beyond the topology.
name: three_finger_continuous
description: Three fingers, continuous lengths, axis tilts, contact height and palm radius, joint limits -- reorient and twist with 6 motors, and how far can the object twist and lift?
units: mm
fingers: 3
palm:
  bases: {pattern: circle, radius: {min: 25, max: 40}, count: 6}
finger:
  topologies: [RR, UR, RU, RRR, PRR, RRP, URR, RRRR]
  axes: [x, y, z, radial, tangential, parallel]
  length: {min: 30, max: 50}
  tilt: {min: -15, max: 15}
  contact: {type: [point, soft], radius: 15, height: {min: 55, max: 70}}
  limits: {R: [-90, 90], P: [-10, 10], U: [[-90, 90], [-90, 90]]}
object: {reference: [0, 0, 60]}
actuation: {policy: budget, max: 6}
primitives: [twist, reorient, lift, key_insertion, writing]
constraints:
  max_actuators: 6
  max_uncontrollable_dof: 0
objectives: [-primitives_met, -range_twist, -range_lift]
rank_by: [-primitives_met, -range_twist, -range_lift, -controllable_dof, uncontrollable_dof, n_actuators, -dexterity]
top: 20
