robot:
  push_turning_radius: -1.0
objects:
  - {name: b1, pose: [1.0, 2.0, 0]}
goals:
  - {name: b1, pose: [1.0, 3.0, 0]}
