objects:
  -se: [3.95, 2.0, 0]}
goals:
  - {name: b1, pose: [1.0, 3.0, 0]}
