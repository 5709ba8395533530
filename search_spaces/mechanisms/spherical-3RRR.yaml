# spherical-3RRR: the spherical 3-RRR parallel manipulator (the "agile eye" family).
# Three limbs of three revolute joints each carry a moving platform (the "object");
# all nine joint axes pass through one point, the centre O = (0, 0, 0).  Each joint
# is written at a point O + k*axis on its axis; the three axes of each limb are
# mutually orthogonal at the reference pose (integer Pythagorean directions) and
# no two of the nine axes are parallel.  Limb i: base joint A_i on the fixed
# base (palm), middle joint B_i, platform joint P_i; the last link is welded to the
# platform (contact `type: rigid`).  The reference pose is far from serial and
# parallel singularities, so finite rotations of 0.3 rad about O are reachable.
# Expected: 3 DOF, spherical motion {S(O)} (every object twist fixes O); the base
# joints A1, A2, A3 are actuated and control it.
# The spatial CGK count is 6(11 - 1 - 12) + 9 = -3 (wrong: the mechanism is
# overconstrained); the spherical count 3(8 - 1 - 9) + 9 = 3 is right.
name: spherical-3RRR
units: mm
object: {reference: [0, 0, 0]}
fingers:
  - name: L1
    joints:
      - {name: A1, type: R, axis: [-3, -12, -4], point: [-9, -36, -12]}
      - {name: B1, type: R, axis: [-4, -3, 12], point: [-12, -9, 36]}
      - {name: P1, type: R, axis: [12, -4, 3], point: [36, -12, 9]}
    contact: {name: C1, type: rigid, point: [36, -12, 9]}
  - name: L2
    joints:
      - {name: A2, type: R, axis: x, point: [40, 0, 0]}
      - {name: B2, type: R, axis: z, point: [0, 0, 40]}
      - {name: P2, type: R, axis: -y, point: [0, -40, 0]}
    contact: {name: C2, type: rigid, point: [0, -40, 0]}
  - name: L3
    joints:
      - {name: A3, type: R, axis: [-1, 4, -8], point: [-4, 16, -32]}
      - {name: B3, type: R, axis: [-4, 7, 4], point: [-16, 28, 16]}
      - {name: P3, type: R, axis: [8, 4, 1], point: [32, 16, 4]}
    contact: {name: C3, type: rigid, point: [32, 16, 4]}
actuated: [A1, A2, A3]
