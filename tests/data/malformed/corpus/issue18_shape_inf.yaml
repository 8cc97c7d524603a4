objects: [{name: a, pose: [1, 1], shape: .inf}]
goals: [{name: a, pose: [2, 2]}]
