objects:
  - {name: b1, pose: [1.0, 2.0, 0]}
ÿeÁ.2#  - {name: b2, pose: [2.0, 2.0, 0]}
goals:
