# schoenflies-4RRRRR: a 4-DOF Schoenflies-motion parallel manipulator, X(z).
# Four limbs carry the moving platform (the "object").  Limb i is a planar RRR
# chain with axes parallel to the palm normal z (joints A_i, B_i, E_i: it generates
# {G(z)}), followed by two revolute joints F_i, P_i with parallel horizontal axes
# u_i (x, y, x + y, x - y for the four limbs); the last link is welded to the
# platform (contact `type: rigid` at P_i).  Each limb's motion set
# {G(z)}.{R(F_i, u_i)}.{R(P_i, u_i)} contains the Schoenflies group
# {X(z)} = {G(z)}.{T(z)}, and exerts one constraint couple normal to z and u_i, so
# the four limbs leave exactly {X(z)}: rotation about z and the three translations.
# Limbs are bent and each distal link F_iP_i leans about 45 degrees out of the
# plane normal to u_i, so the reference pose is not singular and the platform can
# rise and fall several mm.  Actuated: the base joints A_i.
# Expected: 4 DOF, twists = rotation about z + 3 translations.  The CGK count is
# 6(22 - 1 - 24) + 20 = 2: wrong (the couples are redundant: overconstrained).
name: schoenflies-4RRRRR
units: mm
object: {reference: [0, 0, 60]}
fingers:
  - name: L1
    joints:
      - {name: A1, type: R, axis: z, point: [-90, 0, 0]}
      - {name: B1, type: R, axis: z, point: [-70, -30, 0]}
      - {name: E1, type: R, axis: z, point: [-45, 5, 0]}
      - {name: F1, type: R, axis: x, point: [-45, 5, 25]}
      - {name: P1, type: R, axis: x, point: [-30, 35, 55]}
    contact: {name: C1, type: rigid, point: [-30, 35, 55]}
  - name: L2
    joints:
      - {name: A2, type: R, axis: z, point: [0, -90, 0]}
      - {name: B2, type: R, axis: z, point: [35, -70, 0]}
      - {name: E2, type: R, axis: z, point: [5, -45, 0]}
      - {name: F2, type: R, axis: y, point: [5, -45, 30]}
      - {name: P2, type: R, axis: y, point: [-25, -30, 60]}
    contact: {name: C2, type: rigid, point: [-25, -30, 60]}
  - name: L3
    joints:
      - {name: A3, type: R, axis: z, point: [90, 0, 0]}
      - {name: B3, type: R, axis: z, point: [70, 35, 0]}
      - {name: E3, type: R, axis: z, point: [45, -5, 0]}
      - {name: F3, type: R, axis: [1, 1, 0], point: [45, -5, 20]}
      - {name: P3, type: R, axis: [1, 1, 0], point: [10, 20, 60]}
    contact: {name: C3, type: rigid, point: [10, 20, 60]}
  - name: L4
    joints:
      - {name: A4, type: R, axis: z, point: [0, 90, 0]}
      - {name: B4, type: R, axis: z, point: [-35, 70, 0]}
      - {name: E4, type: R, axis: z, point: [-5, 45, 0]}
      - {name: F4, type: R, axis: [1, -1, 0], point: [-5, 45, 25]}
      - {name: P4, type: R, axis: [1, -1, 0], point: [20, 65, 65]}
    contact: {name: C4, type: rigid, point: [20, 65, 65]}
actuated: [A1, A2, A3, A4]
