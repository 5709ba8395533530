# quickstart: two opposed fingers, RR or UR chains -- runs in seconds.
#   handsearch enumerate search_spaces/quickstart.yaml
# Schema: search_spaces/README.md.  Geometry: bases at (+-30, 0, 0); each finger's
# joints stand on the vertical through its base up to height 40; the fingertip contact
# (point contact with friction) sits at radius 15, height 60, leaning inward like the
# paper's 2F-2RR hand (which is one of these layouts).
name: quickstart
description: Two opposed fingers (RR or UR) -- which layouts control a twist about the palm normal?
units: mm
fingers: 2
palm:
  bases: {pattern: opposed, radius: 30}
finger:
  topologies: [RR, UR]
  axes: [tangential, normal, parallel]
  length: 40
  contact: {type: point, radius: 15, height: 60}
object: {reference: [0, 0, 60]}
actuation: all
primitives: [twist, lift, roll, writing]
constraints:
  max_actuators: 6
rank_by: [-primitives_met, -controllable_dof, uncontrollable_dof, n_actuators, -dexterity]
top: 5
