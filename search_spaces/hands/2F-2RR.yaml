# 2F-2RR: the paper's Example 1 (Fig. 3) -- two identical RR fingers, opposed.
# Proximal joints A1, A2 and distal joints B1, B2 all have axes parallel to the
# palm's y axis, so both fingers move in the plane y = 0 (the xz-plane).  The
# fingers are bent at the reference pose (B -> C leans inward), so the reference is
# not a straight-finger singularity.  Contacts C1, C2 are point contacts with
# friction, modelled as spherical pairs {S(C1)}, {S(C2)}.
# Paper's claims: object DOF 4, motion {G(y)}.{R(C1, c1c2)}; all four joints
# actuated leave {R(C1, c1c2)} uncontrollable.
name: 2F-2RR
units: mm
object: {reference: [0, 0, 60]}
fingers:
  - name: f1
    joints:
      - {name: A1, type: R, axis: y, point: [-30, 0, 0]}
      - {name: B1, type: R, axis: y, point: [-30, 0, 40]}
    contact: {name: C1, type: point, point: [-15, 0, 60]}
  - name: f2
    joints:
      - {name: A2, type: R, axis: y, point: [30, 0, 0]}
      - {name: B2, type: R, axis: y, point: [30, 0, 40]}
    contact: {name: C2, type: point, point: [15, 0, 60]}
actuated: [A1, B1, A2, B2]
