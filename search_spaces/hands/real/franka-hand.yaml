# imported from example-robot-data:panda_description/urdf/panda.urdf by handsearch import-urdf
# command: handsearch import-urdf example-robot-data:panda_description/urdf/panda.urdf --palm panda_hand --tip panda_leftfinger --tip panda_rightfinger --tip-offset=0,0,0.045 -o search_spaces/hands/real/franka-hand.yaml
# pose (source joint names; radians, file lengths):
#   panda_finger_joint1 = 0.0288854382
#   panda_finger_joint2 = 0.0288854382
name: panda
units: mm
object:
  reference: [0.0, 0.0, 103.4]
fingers:
- name: panda_leftfinger
  joints:
  - name: panda_finger_joint1
    type: P
    axis: y
    point: [0.0, 28.885438, 58.4]
    limits: [-28.8854382, 11.1145618]
    source_name: panda_finger_joint1
  contact:
    name: C1
    type: point
    point: [0.0, 28.885438, 103.4]
    source_name: panda_leftfinger
- name: panda_rightfinger
  joints:
  - name: panda_finger_joint2
    type: P
    axis: -y
    point: [0.0, -28.885438, 58.4]
    limits: [-28.8854382, 11.1145618]
    source_name: panda_finger_joint2
  contact:
    name: C2
    type: point
    point: [0.0, -28.885438, 103.4]
    source_name: panda_rightfinger
actuated: [mimic_panda_finger_joint1]
couplings:
- name: mimic_panda_finger_joint1
  joints: [panda_finger_joint1, panda_finger_joint2]
  ratios: [1.0, 1.0]
  type: linkage
