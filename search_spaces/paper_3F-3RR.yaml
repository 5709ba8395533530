# The paper's 3F-3RR hand (Example 2, Fig. 4) as a fixed design space: one layout.
# Same geometry as search_spaces/hands/3F-3RR.yaml: fingers 1, 2 as in 2F-2RR (axes y),
# the thumb at (0, 30, 0) with axes x, contact (0, 15, 60).
name: paper_3F-3RR
fingers:
  - {base: [-30, 0, 0], topologies: [RR], axes: [y], length: 40, contact: {radius: 15, height: 60}}
  - {base: [30, 0, 0], topologies: [RR], axes: [y], length: 40, contact: {radius: 15, height: 60}}
  - {base: [0, 30, 0], topologies: [RR], axes: [x], length: 40, contact: {radius: 15, height: 60}}
object: {reference: [0, 0, 60]}
actuation: all
primitives: [lift, writing, pitch, roll, twist]
top: 1
