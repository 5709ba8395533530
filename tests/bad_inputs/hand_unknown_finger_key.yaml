# expect: fingers[0].joint | did you mean 'joints'
fingers:
  - joint: []
    contact: {name: C1, type: point, point: [-15, 0, 60]}
