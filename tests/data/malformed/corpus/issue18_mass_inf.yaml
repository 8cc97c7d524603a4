objects: [{name: a, pose: [1, 1], mass: .inf}]
goals: [{name: a, pose: [2, 2]}]
