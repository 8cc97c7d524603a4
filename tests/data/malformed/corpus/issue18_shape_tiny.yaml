objects: [{name: a, pose: [1, 1], shape: 1e-300}]
goals: [{name: a, pose: [2, 2]}]
