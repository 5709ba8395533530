# two_finger_continuous: two opposed fingers with continuous geometry and joint limits --
# how far can they lift and slide the object?  For `handsearch search` only.
#   handsearch search search_spaces/two_finger_continuous.yaml --trials 600 --jobs 2
# Schema: search_spaces/README.md.  Two opposed bases on a circle of radius 20-40 (the
# palm radius is a search parameter); chains of two or three joints (R, P), every axis a
# palm direction or a relation; finger lengths anywhere in 25-50, every joint axis tilted
# by up to 10 degrees, the contact at radius 15 and height 55-70.  Revolute joints turn
# at most 90 degrees either way from the reference, prismatic ones slide 10 mm.  The search
# maximises the lift and slide ranges (range_lift, range_slide_x: t+ - t-, in mm, of the
# judge's continuation within the limits) and asks for lift of at least 5 mm.
name: two_finger_continuous
description: Two opposed fingers, continuous lengths, tilts, contact height and palm radius, joint limits -- how far can they lift and slide the object?
units: mm
fingers: 2
palm:
  bases: {pattern: opposed, radius: {min: 20, max: 40}}
finger:
  topologies: [RR, RRR, PRR, RRP]
  axes: [x, y, z, radial, tangential, parallel]
  length: {min: 25, max: 50}
  tilt: {min: -10, max: 10}
  contact: {type: point, radius: 15, height: {min: 55, max: 70}}
  limits: {R: [-90, 90], P: [-10, 10]}
object: {reference: [0, 0, 60]}
actuation: all
primitives: [{lift: {min_range: 5}}, slide_x, twist]
constraints:
  max_actuators: 6
objectives: [-range_lift, -range_slide_x]
rank_by: [-primitives_met, -range_lift, -range_slide_x, n_actuators, -dexterity]
top: 10
