# The paper's 2F-2RR hand (Example 1, Fig. 3) as a fixed design space: one layout.
# Same geometry as search_spaces/hands/2F-2RR.yaml: bases (-30,0,0), (30,0,0); joints
# on the vertical up to height 40 with axes parallel to y; point contacts at radius 15,
# height 60.  `handsearch enumerate` on it checks the primitives on the paper's hand.
name: paper_2F-2RR
fingers:
  - {base: [-30, 0, 0], topologies: [RR], axes: [y], length: 40, contact: {radius: 15, height: 60}}
  - {base: [30, 0, 0], topologies: [RR], axes: [y], length: 40, contact: {radius: 15, height: 60}}
object: {reference: [0, 0, 60]}
actuation: all
primitives: [writing, lift, slide_x, pitch, twist, roll, reorient]
top: 1
