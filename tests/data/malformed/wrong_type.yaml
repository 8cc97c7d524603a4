objects:
  - {name: b1, pose: [1.0, "two", 0]}
goals:
  - {name: b1, pose: [1.0, 3.0, 0]}
