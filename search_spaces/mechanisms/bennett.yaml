# bennett: the Bennett linkage (1903), a paradoxical spatial 4R loop.
# Four revolute axes through the vertices of a skew isogram P1 P2 P3 P4 (opposite
# sides equal: |P1P2| = |P3P4| = 55, |P2P3| = |P4P1| = sqrt(4625) ~ 68.0; the
# quadrilateral is symmetric under the half turn about z).  The axis at each vertex
# is normal to the two sides that meet there, axis_i = (P_i - P_(i-1)) x (P_(i+1) - P_i),
# so each side is the common normal of its two axes with zero offsets, opposite
# twist angles are equal (50.12 and 71.60 degrees) and Bennett's condition
# a / sin(alpha) = b / sin(beta) holds exactly.  All coordinates are integers.
# Links: the palm carries P4 and P1, the coupler (the "object") carries P2 and P3.
# Finger f1: R at P1 then R at P2 (welded to the object); finger f2: R at P4 then R
# at P3 (welded to the object).
# Expected: 1 DOF (a finite motion: the object moves along a one-parameter set that
# is not a subgroup).  The CGK count is 6(6 - 1 - 6) + 4 = -2: it claims an
# overconstrained structure, the paradox that makes this a test of the counting.
name: bennett
units: mm
object: {reference: [0, 0, 35]}
fingers:
  - name: f1
    joints:
      - {name: A1, type: R, axis: [21, -7, 24], point: [40, 0, 0]}
      - {name: B1, type: R, axis: [0, -7, 6], point: [10, 30, 35]}
    contact: {name: C1, type: rigid, point: [10, 30, 35]}
  - name: f2
    joints:
      - {name: A2, type: R, axis: [0, 7, 6], point: [-10, -30, 35]}
      - {name: B2, type: R, axis: [-21, 7, 24], point: [-40, 0, 0]}
    contact: {name: C2, type: rigid, point: [-40, 0, 0]}
actuated: [A1]
