# planar-3RRR: the planar 3-RRR parallel manipulator, written as a "hand".
# A moving triangular platform (the "object") is carried by three limbs (the
# "fingers").  Each limb is a chain of three revolute joints whose axes are all
# parallel to the palm normal z, all in the plane z = 0: base joint A_i on the
# fixed base (the palm), elbow B_i, and platform joint P_i; the limb's last link is
# welded to the platform (contact `type: rigid` at P_i), so P_i is the platform
# revolute pair.  Limbs are bent (A_i, B_i, P_i not collinear) and the three distal
# links B_iP_i do not meet in one point, so the reference pose is neither a serial
# nor a parallel singularity.
# Expected: 3 DOF, planar motion {G(z)} (rotation about z, translations along x, y);
# the base joints A1, A2, A3 are actuated and control it (uncontrollable {I}).
# The spatial CGK count is 6(11 - 1 - 12) + 9 = -3: it fails for this
# overconstrained (planar) mechanism; the planar count 3(8 - 1 - 9) + 9 = 3 is right.
name: planar-3RRR
units: mm
object: {reference: [50, 30, 0]}
fingers:
  - name: L1
    joints:
      - {name: A1, type: R, axis: z, point: [0, 0, 0]}
      - {name: B1, type: R, axis: z, point: [10, 30, 0]}
      - {name: P1, type: R, axis: z, point: [40, 25, 0]}
    contact: {name: C1, type: rigid, point: [40, 25, 0]}
  - name: L2
    joints:
      - {name: A2, type: R, axis: z, point: [100, 0, 0]}
      - {name: B2, type: R, axis: z, point: [90, 30, 0]}
      - {name: P2, type: R, axis: z, point: [60, 25, 0]}
    contact: {name: C2, type: rigid, point: [60, 25, 0]}
  - name: L3
    joints:
      - {name: A3, type: R, axis: z, point: [50, 87, 0]}
      - {name: B3, type: R, axis: z, point: [75, 60, 0]}
      - {name: P3, type: R, axis: z, point: [50, 42, 0]}
    contact: {name: C3, type: rigid, point: [50, 42, 0]}
actuated: [A1, A2, A3]
