# two_finger: every two-finger layout on a four-base palm -- exhaustively enumerable.
#   handsearch enumerate search_spaces/two_finger.yaml --jobs 2
# Schema: search_spaces/README.md.  Bases on a circle of radius 30 at 0, 90, 180 and
# 270 degrees; two fingers take two distinct bases (adjacent or opposed).  Chains of
# two or three joints; every joint axis is one of the palm's x, y, z or a relation
# (radial, tangential, parallel to the previous joint).  Joints stand on the vertical
# through the base up to height 30 or 40; the contact sits at radius 15, height 60.
name: two_finger
description: Two fingers on a four-base palm, chains of 2-3 joints -- controllable twist and lift with at most 5 motors.
units: mm
fingers: 2
palm:
  bases: {pattern: circle, radius: 30, count: 4}
finger:
  topologies: [RR, PR, RP, UR, RU, RRR]
  axes: [x, y, z, radial, tangential, parallel]
  length: [30, 40]
  contact: {type: point, radius: 15, height: 60}
object: {reference: [0, 0, 60]}
actuation: all
primitives: [twist, lift, roll, pitch, writing, slide_x]
constraints:
  max_actuators: 5
rank_by: [-primitives_met, -controllable_dof, uncontrollable_dof, n_actuators, -dexterity]
top: 20
