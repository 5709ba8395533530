# tsai-3UPU: Tsai's translational 3-UPU parallel manipulator.
# Three legs join the fixed base (palm, plane z = 0) to the moving platform (the
# "object", plane z = 60).  Leg i: a universal joint U_i at the base point A_i, a
# prismatic joint D_i along the leg (from A_i to B_i), and a universal joint V_i at
# the platform point B_i, whose last link is welded to the platform (contact
# `type: rigid` at B_i).  Tsai's conditions: the first axis a_i of U_i is parallel to
# the last axis of V_i (a_i is horizontal and normal to the leg), and the second axis
# b_i of U_i is parallel to the first axis of V_i (b_i = a_i x leg).
# Each leg then exerts one constraint couple along a_i x b_i (parallel to the leg);
# the three legs are not parallel to one plane, so the platform cannot rotate.
# Expected: 3 DOF, pure translation {T} (zero rotation part in every twist, at
# every configuration); the prismatic joints D1, D2, D3 are actuated and control it.
# The CGK count is 6(11 - 1 - 12) + 15 = 3: right in number, silent on the kind
# (a general 3-UPU also has CGK 3 but rotates).
name: tsai-3UPU
units: mm
object: {reference: [0, 0, 60]}
fingers:
  - name: L1
    joints:
      - {name: U1, type: U, axes: [[1, 0, 0], [0, 2, 1]], point: [0, 60, 0]}
      - {name: D1, type: P, axis: [0, -1, 2]}
      - {name: V1, type: U, axes: [[0, 2, 1], [1, 0, 0]], point: [0, 30, 60]}
    contact: {name: C1, type: rigid, point: [0, 30, 60]}
  - name: L2
    joints:
      - {name: U2, type: U, axes: [[1, -2, 0], [-8, -4, 5]], point: [-60, -30, 0]}
      - {name: D2, type: P, axis: [2, 1, 4]}
      - {name: V2, type: U, axes: [[-8, -4, 5], [1, -2, 0]], point: [-30, -15, 60]}
    contact: {name: C2, type: rigid, point: [-30, -15, 60]}
  - name: L3
    joints:
      - {name: U3, type: U, axes: [[1, 2, 0], [8, -4, 5]], point: [60, -30, 0]}
      - {name: D3, type: P, axis: [-2, 1, 4]}
      - {name: V3, type: U, axes: [[8, -4, 5], [1, 2, 0]], point: [30, -15, 60]}
    contact: {name: C3, type: rigid, point: [30, -15, 60]}
actuated: [D1, D2, D3]
