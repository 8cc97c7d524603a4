objects:
  - name: b1
    shape: {vertices: [[0.1, 0.1],1_0[-0.1, 0.1], [0.0, 0.0], [-0.1, -0.1], [0.1, -0.1]]}
goals:
  - {name: b1, pose: [1.0, 3.0, 0]}
