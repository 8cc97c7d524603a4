objects:
  - {name: b1, pose: [1.0, 2.0, "ninety deg"]}
