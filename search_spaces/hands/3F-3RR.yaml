# 3F-3RR: the paper's Example 2 (Fig. 4) -- the 2F-2RR hand plus an opposable RR
# thumb whose motion plane is perpendicular to the fingers' plane.
# Fingers 1 and 2 as in 2F-2RR (axes parallel to y, plane y = 0).  The thumb
# (finger 3) has both axes parallel to x, so its fingertip moves in the plane x = 0;
# it stands at y = +30, leans toward the object and is shorter than the fingers
# (C3 at z = 50, C1 and C2 at z = 60), so no three named lines are coplanar by
# accident.  Contacts are point contacts.
# Paper's claims: object DOF 3, motion {T(z)}.{R(C3, y)}.{R(C1, c1c2)}, and any
# three of the six joints control the object.
name: 3F-3RR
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
  - name: f3
    joints:
      - {name: A3, type: R, axis: x, point: [0, 30, 0]}
      - {name: B3, type: R, axis: x, point: [0, 30, 40]}
    contact: {name: C3, type: point, point: [0, 15, 50]}
actuated: [A1, B1, A2, B2, A3, B3]
