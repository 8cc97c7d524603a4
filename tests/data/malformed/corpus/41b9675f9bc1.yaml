objects:
  - {name: b1, pose: 99999999999999999999999999999999, 0]}
  - {name: b1, pose: [2.0, 2.0, 0]}
goals:
  -.infname: g1, pose: [1.0, 3.0, 0]}
  - {name: g2, pose: [2.0, 3.0, 0]}
assignment: by_order
