# three_finger: three fingers on a six-base palm -- far too many layouts to enumerate
# (about 1e13 raw option combinations, 1e10 candidates); for the optimiser of the next
# issue.  `handsearch enumerate` draws `sample` seeded random layouts instead.
# Bases on a circle of radius 30 every 60 degrees; chains of 2-4 joints; finger length
# 30-50 in three steps; contact point or soft; an actuator budget of 6 (the tool picks
# the best actuated subset of each layout).
name: three_finger
description: Three fingers on a six-base palm with 6 motors -- reorient and twist the object.
units: mm
fingers: 3
palm:
  bases: {pattern: circle, radius: 30, count: 6}
finger:
  topologies: [RR, UR, RU, RRR, PRR, RRP, URR, RRRR]
  axes: [x, y, z, radial, tangential, parallel]
  length: {min: 30, max: 50, num: 3}
  contact: {type: [point, soft], radius: 15, height: 60}
object: {reference: [0, 0, 60]}
actuation: {policy: budget, max: 6}
primitives: [twist, reorient, lift, key_insertion, writing]
constraints:
  max_actuators: 6
  max_uncontrollable_dof: 0
rank_by: [-primitives_met, -controllable_dof, uncontrollable_dof, n_actuators, -dexterity]
top: 20
sample: 20000
