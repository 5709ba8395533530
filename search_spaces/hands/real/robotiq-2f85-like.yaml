# A Robotiq 2F-85-like parallel gripper, written from its published kinematics: each finger
# is a four-bar parallelogram (outer knuckle A, inner finger joint B) whose pad keeps its
# orientation, B = -A, and one motor closes both fingers symmetrically (the URDF of the
# 2F-85 writes the same with mimic joints).  Lengths approximate the 2F-85: knuckles 61 mm
# apart at 55 mm above the palm, 57 mm parallelogram links, pads 85 mm apart when open.
# The fingertip grasp (parallel mode); the adaptive mode (a spring lets a finger fold
# around the object) is not modelled.
# Palm frame: z the palm normal (the gripper's approach direction), fingers close along x.
name: robotiq-2f85-like
units: mm
fingers:
  - name: left
    joints:
      - {name: A1, type: R, axis: y, point: [-30.6, 0, 54.9]}
      - {name: B1, type: R, axis: y, point: [-62.6, 0, 102.2]}
    contact: {name: C1, type: point, point: [-42.5, 0, 145]}
  - name: right
    joints:
      - {name: A2, type: R, axis: -y, point: [30.6, 0, 54.9]}
      - {name: B2, type: R, axis: -y, point: [62.6, 0, 102.2]}
    contact: {name: C2, type: point, point: [42.5, 0, 145]}
couplings:
  - {name: motor, joints: [A1, B1, A2, B2], ratios: [1, -1, 1, -1]}
actuated: [motor]
