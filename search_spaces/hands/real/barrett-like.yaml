# A BarrettHand-like layout (BH8-280), written from its published kinematics:
#   link lengths as the BH8 manual's Denavit-Hartenberg table is usually quoted (spread axis
#   to proximal joint A1 = 50 mm, proximal link A2 = 70 mm, distal link A3 = 50 mm, Aw = 25 mm;
#   not re-checked against the manual when this file was written), simplified: no D3
#   offset, straight links, the F3 knuckle placed opposite F1 and F2;
#   couplings after the manual: F1 and F2 spread "synchronously and symmetrically" on one
#   motor, and each finger's proximal and distal joints are driven by one motor through the
#   TorqueSwitch at motor-to-joint ratios 125:1 (proximal) and 93.75:1 (distal) (Barrett's
#   BH8-280 kinematics page), i.e. the distal joint turns 4/3 as far as the proximal one
#   (modelled before breakaway: a linkage).
# Palm frame: z the palm normal; F1, F2 on the +y side, F3 (no spread) opposite them.
name: barrett-like
units: mm
fingers:
  - name: F1
    joints:
      - {name: A1, type: R, axis: z, point: [-25, 0, 0]}       # spread
      - {name: B1, type: R, axis: x, point: [-25, 50, 0]}      # proximal
      - {name: E1, type: R, axis: x, point: [-25, 50, 70]}     # distal
    contact: {name: C1, type: point, point: [-25, 20, 110]}
  - name: F2
    joints:
      - {name: A2, type: R, axis: z, point: [25, 0, 0]}
      - {name: B2, type: R, axis: x, point: [25, 50, 0]}
      - {name: E2, type: R, axis: x, point: [25, 50, 70]}
    contact: {name: C2, type: point, point: [25, 20, 110]}
  - name: F3
    joints:
      - {name: B3, type: R, axis: -x, point: [0, -50, 0]}
      - {name: E3, type: R, axis: -x, point: [0, -50, 70]}
    contact: {name: C3, type: point, point: [0, -20, 110]}
couplings:
  - {name: spread, joints: [A1, A2], ratios: [1, -1]}
  - {name: M1, joints: [B1, E1], ratios: [1, "4/3"]}
  - {name: M2, joints: [B2, E2], ratios: [1, "4/3"]}
  - {name: M3, joints: [B3, E3], ratios: [1, "4/3"]}
actuated: [spread, M1, M2, M3]
