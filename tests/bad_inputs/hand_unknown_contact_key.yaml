# expect: fingers[0].contact.normals | did you mean 'normal'
fingers:
  - name: f1
    joints:
      - {name: A1, type: R, axis: y, point: [-30, 0, 0]}
      - {name: B1, type: R, axis: y, point: [-30, 0, 40]}
    contact: {name: C1, type: point, point: [-15, 0, 60], normals: z}
  - name: f2
    joints:
      - {name: A2, type: R, axis: y, point: [30, 0, 0]}
      - {name: B2, type: R, axis: y, point: [30, 0, 40]}
    contact: {name: C2, type: point, point: [15, 0, 60]}
