objects: [{name: a, pose: [1, 1], friction: .nan}]
goals: [{name: a, pose: [2, 2]}]
