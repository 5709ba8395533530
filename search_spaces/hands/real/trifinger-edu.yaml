# imported from robot-properties-fingers:urdf/edu/trifingeredu.urdf by handsearch import-urdf
# command: handsearch import-urdf robot-properties-fingers:urdf/edu/trifingeredu.urdf --palm base_link --tip finger_tip_link_0 --tip finger_tip_link_120 --tip finger_tip_link_240 -o search_spaces/hands/real/trifinger-edu.yaml
# pose (source joint names; radians, file lengths):
#   finger_base_to_upper_joint_0 = 0.185407356
#   finger_upper_to_middle_joint_0 = -0.414583451
#   finger_middle_to_lower_joint_0 = 1.11244414
#   finger_base_to_upper_joint_120 = -0.0437687395
#   finger_upper_to_middle_joint_120 = -0.643759547
#   finger_middle_to_lower_joint_120 = 0.654091945
#   finger_base_to_upper_joint_240 = -0.272944835
#   finger_upper_to_middle_joint_240 = 0.697860684
#   finger_middle_to_lower_joint_240 = 0.195739754
name: trifingeredu
units: mm
object:
  reference: [-121.601711, 4.923578, 24.869732]
fingers:
- name: finger_tip_link_0
  joints:
  - name: finger_base_to_upper_joint_0
    type: R
    axis: y
    point: [0.0, 45.5, 283.0]
    limits: [-1.756203683, 1.385388971]
    source_name: finger_base_to_upper_joint_0
  - name: finger_upper_to_middle_joint_0
    type: R
    axis: [0.982861237361, 0.0, -0.1843469232]
    point: [-13.760057, 45.5, 285.580857]
    limits: [-1.156212875, 1.985379778]
    source_name: finger_upper_to_middle_joint_0
  - name: finger_middle_to_lower_joint_0
    type: R
    axis: [0.982861237361, 0.0, -0.1843469232]
    point: [-77.564983, -18.949393, 148.549073]
    limits: [-4.254036789, 2.029148518]
    source_name: finger_middle_to_lower_joint_0
  contact:
    name: C1
    type: point
    point: [-108.02788, 83.863403, 29.529995]
    source_name: finger_tip_link_0
- name: finger_tip_link_120
  joints:
  - name: finger_base_to_upper_joint_120
    type: R
    axis: [0.866025403784, -0.5, 0.0]
    point: [39.404156, -22.75, 283.0]
    limits: [-1.527027587, 1.614565066]
    source_name: finger_base_to_upper_joint_120
  - name: finger_upper_to_middle_joint_120
    type: R
    axis: [-0.499521150812, -0.865196012661, 0.043754766227]
    point: [46.397452, -10.637256, 282.387433]
    limits: [-0.92703678, 2.214555874]
    source_name: finger_upper_to_middle_joint_120
  - name: finger_middle_to_lower_joint_120
    type: R
    axis: [-0.499521150812, -0.865196012661, 0.043754766227]
    point: [-20.862327, 64.931543, 152.896193]
    limits: [-3.795684598, 2.487500709]
    source_name: finger_middle_to_lower_joint_120
  contact:
    name: C2
    type: point
    point: [-18.934679, 64.964019, -7.292081]
    source_name: finger_tip_link_120
- name: finger_tip_link_240
  joints:
  - name: finger_base_to_upper_joint_240
    type: R
    axis: [-0.866025403784, -0.5, 0.0]
    point: [-39.404156, -22.75, 283.0]
    limits: [-1.297851492, 1.843741162]
    source_name: finger_base_to_upper_joint_240
  - name: finger_upper_to_middle_joint_240
    type: R
    axis: [-0.481490619244, 0.833966215898, 0.269568422337]
    point: [-32.663287, -34.425527, 279.226042]
    limits: [-2.268657011, 0.872935642]
    source_name: finger_upper_to_middle_joint_240
  - name: finger_middle_to_lower_joint_240
    type: R
    axis: [-0.481490619244, 0.833966215898, 0.269568422337]
    point: [-120.193824, -88.443782, 151.07404]
    limits: [-3.337332407, 2.9458529]
    source_name: finger_middle_to_lower_joint_240
  contact:
    name: C3
    type: point
    point: [-237.842574, -134.056687, 52.371281]
    source_name: finger_tip_link_240
actuated: [finger_base_to_upper_joint_0, finger_upper_to_middle_joint_0, finger_middle_to_lower_joint_0,
  finger_base_to_upper_joint_120, finger_upper_to_middle_joint_120, finger_middle_to_lower_joint_120,
  finger_base_to_upper_joint_240, finger_upper_to_middle_joint_240, finger_middle_to_lower_joint_240]
