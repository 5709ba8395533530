# imported from example-robot-data:allegro_hand_description/urdf/allegro_right_hand.urdf by handsearch import-urdf
# command: handsearch import-urdf example-robot-data:allegro_hand_description/urdf/allegro_right_hand.urdf --palm palm_link --tip link_3.0_tip --tip link_7.0_tip --tip link_11.0_tip --tip link_15.0_tip -o search_spaces/hands/real/allegro.yaml
# pose (source joint names; radians, file lengths):
#   joint_0.0 = 0.0554759747
#   joint_1.0 = 0.468669384
#   joint_2.0 = 1.100887
#   joint_3.0 = 0.669795418
#   joint_4.0 = 0.0292837724
#   joint_5.0 = 0.418346918
#   joint_6.0 = 1.048419
#   joint_7.0 = 0.618386255
#   joint_8.0 = -0.218812329
#   joint_9.0 = 0.844685686
#   joint_10.0 = 0.551435006
#   joint_11.0 = 1.05393167
#   joint_12.0 = 0.597331273
#   joint_13.0 = 0.661001293
#   joint_14.0 = 0.568247055
#   joint_15.0 = 1.19633773
name: allegro_hand_right
units: mm
object:
  reference: [83.2829, 14.721543, 28.815454]
fingers:
- name: link_3_0_tip
  joints:
  - name: joint_0_0
    type: R
    axis: [0.0, 0.087155742698, 0.996194698096]
    point: [0.0, 43.5, -1.542]
    limits: [-0.525475975, 0.414524025]
    source_name: joint_0.0
  - name: joint_1_0
    type: R
    axis: [-0.055447523764, 0.994662154883, -0.087021662541]
    point: [0.0, 44.929354, 14.795593]
    limits: [-0.664669384, 1.141330616]
    source_name: joint_1.0
  - name: joint_2_0
    type: R
    axis: [-0.055447523764, 0.994662154883, -0.087021662541]
    point: [24.354251, 50.47559, 62.671576]
    limits: [-1.274887001, 0.608112999]
    source_name: joint_2.0
  - name: joint_3_0
    type: R
    axis: [-0.055447523764, 0.994662154883, -0.087021662541]
    point: [62.695148, 52.600821, 62.533438]
    limits: [-0.896795418, 0.948204582]
    source_name: joint_3.0
  contact:
    name: C1
    type: point
    point: [83.614882, 52.3157, 45.945086]
    source_name: link_3.0_tip
- name: link_7_0_tip
  joints:
  - name: joint_4_0
    type: R
    axis: z
    point: [0.0, 0.0, 0.7]
    limits: [-0.499283772, 0.440716228]
    source_name: joint_4.0
  - name: joint_5_0
    type: R
    axis: [-0.02927958726, 0.999571260976, 0.0]
    point: [0.0, 0.0, 17.1]
    limits: [-0.614346918, 1.191653082]
    source_name: joint_5.0
  - name: joint_6_0
    type: R
    axis: [-0.02927958726, 0.999571260976, 0.0]
    point: [21.928121, 0.642322, 66.443135]
    limits: [-1.222419004, 0.660580996]
    source_name: joint_6.0
  - name: joint_7_0
    type: R
    axis: [-0.02927958726, 0.999571260976, 0.0]
    point: [60.104145, 1.760579, 70.430701]
    limits: [-0.845386255, 0.999613745]
    source_name: joint_7.0
  contact:
    name: C2
    type: point
    point: [83.339461, 2.441192, 57.294991]
    source_name: link_7.0_tip
- name: link_11_0_tip
  joints:
  - name: joint_8_0
    type: R
    axis: [0.0, -0.087155742698, 0.996194698096]
    point: [0.0, -43.5, -1.542]
    limits: [-0.251187671, 0.688812329]
    source_name: joint_8.0
  - name: joint_9_0
    type: R
    axis: [0.217070424085, 0.972441377959, 0.085077596466]
    point: [0.0, -44.929354, 14.795593]
    limits: [-1.040685686, 0.765314314]
    source_name: joint_9.0
  - name: joint_10_0
    type: R
    axis: [0.217070424085, 0.972441377959, 0.085077596466]
    point: [39.416369, -56.786022, 49.749409]
    limits: [-0.725435006, 1.157564994]
    source_name: joint_10.0
  - name: joint_11_0
    type: R
    axis: [0.217070424085, 0.972441377959, 0.085077596466]
    point: [76.330356, -65.545081, 55.682069]
    limits: [-1.280931674, 0.564068326]
    source_name: joint_11.0
  contact:
    name: C3
    type: point
    point: [92.951599, -67.434676, 34.872126]
    source_name: link_11.0_tip
- name: link_15_0_tip
  joints:
  - name: joint_12_0
    type: R
    axis: [7.8e-11, -0.087155741807, -0.996194698174]
    point: [-18.2, 19.333, -45.987]
    limits: [-0.334331273, 0.798668727]
    source_name: joint_12.0
  - name: joint_13_0
    type: R
    axis: [0.562437869224, 0.82369317705, -0.072063814387]
    point: [8.375469, 47.043665, -75.514505]
    limits: [-0.766001293, 0.501998707]
    source_name: joint_13.0
  - name: joint_14_0
    type: R
    axis: [0.652688889901, -0.495792144437, -0.572876393748]
    point: [18.330619, 61.623034, -76.790034]
    limits: [-0.757247055, 1.075752945]
    source_name: joint_14.0
  - name: joint_15_0
    type: R
    axis: [0.652688889901, -0.495792144437, -0.572876393748]
    point: [56.737605, 89.6957, -57.327536]
    limits: [-1.358337731, 0.522662269]
    source_name: joint_15.0
  contact:
    name: C4
    type: point
    point: [73.22566, 71.563957, -22.850385]
    source_name: link_15.0_tip
actuated: [joint_0_0, joint_1_0, joint_2_0, joint_3_0, joint_4_0, joint_5_0, joint_6_0,
  joint_7_0, joint_8_0, joint_9_0, joint_10_0, joint_11_0, joint_12_0, joint_13_0,
  joint_14_0, joint_15_0]
