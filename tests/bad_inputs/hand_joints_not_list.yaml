# expect: fingers[0].joints | must be a list of joints
fingers:
  - joints: 5
    contact: {name: C1, type: point, point: [-15, 0, 60]}
