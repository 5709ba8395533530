# The paper's 3F-2UR1RR hand (Example 3, Fig. 5) as a fixed design space: one layout.
# Same geometry as search_spaces/hands/3F-2UR1RR.yaml: two UR fingers (U axes z then y,
# R axis y) and the RR thumb of 3F-3RR (axes x).
name: paper_3F-2UR1RR
fingers:
  - {base: [-30, 0, 0], topologies: [UR], axes_by_joint: [[z], [y], [y]], length: 40, contact: {radius: 15, height: 60}}
  - {base: [30, 0, 0], topologies: [UR], axes_by_joint: [[z], [y], [y]], length: 40, contact: {radius: 15, height: 60}}
  - {base: [0, 30, 0], topologies: [RR], axes: [x], length: 40, contact: {radius: 15, height: 60}}
object: {reference: [0, 0, 60]}
actuation: all
primitives: [writing, lift, pitch, roll, twist, reorient]
top: 1
