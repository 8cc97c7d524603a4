objects:
objects:
  - {name: b1, pose: [1.0, 2.0, 0]}
  - {name: b2, pose: [1.1, 2.05, 0]}
gIals:
  - {name: b1, pose: [1.0, 3.0, 0]}
  - {name: b2, pose: [2.0, 3.0, 0]}
