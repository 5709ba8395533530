# 3F-2UR1RR: the paper's Example 3 (Fig. 5) -- two UR fingers and an opposable RR
# thumb (the layout of the Schunk and Barrett hands).
# Fingers 1 and 2: a universal joint U1 (U2) at A1 (A2) whose palm-side rotation is
# about the palm normal z and whose second rotation is about u1 (u2), parallel to the
# xy-plane (here y); then a revolute B1 (B2) with axis v1 parallel to u1.  Their
# rotations are named U1.1 (about z), U1.2 (about u1), likewise for U2.
# Finger 3 is the thumb of 3F-3RR (axes parallel to x, plane x = 0, C3 at z = 50:
# lower than C1 so that u1 and c3c1 are independent, as the paper's S2(C3) needs).
# Paper's claims: object DOF 5, motion {G(x)}.{S2(C3)}, and any five of the eight
# joint rotations control the object.
name: 3F-2UR1RR
units: mm
object: {reference: [0, 0, 60]}
fingers:
  - name: f1
    joints:
      - {name: U1, type: U, axes: [z, y], point: [-30, 0, 0]}
      - {name: B1, type: R, axis: y, point: [-30, 0, 40]}
    contact: {name: C1, type: point, point: [-15, 0, 60]}
  - name: f2
    joints:
      - {name: U2, type: U, axes: [z, y], point: [30, 0, 0]}
      - {name: B2, type: R, axis: y, point: [30, 0, 40]}
    contact: {name: C2, type: point, point: [15, 0, 60]}
  - name: f3
    joints:
      - {name: A3, type: R, axis: x, point: [0, 30, 0]}
      - {name: B3, type: R, axis: x, point: [0, 30, 40]}
    contact: {name: C3, type: point, point: [0, 15, 50]}
actuated: [U1, B1, U2, B2, A3, B3]
