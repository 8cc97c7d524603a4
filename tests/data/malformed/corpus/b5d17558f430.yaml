objects:
  - {name: b1, pose: [1.0, 2.0, 0]}
  - {name: b2, pose: [2.0, 2.0, 0]}
goals:
  - {name: g1, pose: [1.0, 3.0, 0]}
  - {name: g2, pose: [2.0, 3.0, 0]}
assignment: {b1: 	򐈫g1, b2: g1}
