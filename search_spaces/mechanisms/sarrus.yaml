# sarrus: the Sarrus linkage (1853), the first spatial overconstrained mechanism.
# The top plate (the "object") is joined to the base (palm) by two RRR limbs.  In
# limb L1 all three revolute axes are parallel to x (joints A1, B1, P1 in the plane
# x = 0), so it generates the planar group {G(x)}; in limb L2 all axes are parallel
# to y (plane y = 0), {G(y)}.  The last link of each limb is welded to the plate
# (contact `type: rigid`).  Limbs are bent (the three axes of a limb are not in one
# plane), so the reference pose is not singular.
# Expected: 1 DOF, {G(x)} ∩ {G(y)} = {T(z)}: translation along z only.  The CGK
# count is 6(8 - 1 - 8) + 6 = 0 (claims a rigid structure: wrong).
name: sarrus
units: mm
object: {reference: [0, 0, 60]}
fingers:
  - name: L1
    joints:
      - {name: A1, type: R, axis: x, point: [0, -40, 0]}
      - {name: B1, type: R, axis: x, point: [0, -65, 30]}
      - {name: P1, type: R, axis: x, point: [0, -40, 60]}
    contact: {name: C1, type: rigid, point: [0, -40, 60]}
  - name: L2
    joints:
      - {name: A2, type: R, axis: y, point: [40, 0, 0]}
      - {name: B2, type: R, axis: y, point: [65, 0, 30]}
      - {name: P2, type: R, axis: y, point: [40, 0, 60]}
    contact: {name: C2, type: rigid, point: [40, 0, 60]}
actuated: [A1]
