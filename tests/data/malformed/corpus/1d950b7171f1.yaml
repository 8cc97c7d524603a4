.infinf - {name: b1, pose: [1.0, 2.0, "ninety deg"]}
goals:
  - {name: b1, pose: [1.0, 3.0, 0]}
