workspace: {resolution: .inf}
objects: [{name: a, pose: [1, 1]}]
goals: [{name: a, pose: [2, 2]}]
