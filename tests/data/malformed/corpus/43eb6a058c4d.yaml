objects:
  - {name: b1, pose: [1.0, "two", 0]}
goals:
 