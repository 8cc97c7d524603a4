goals:
- name: A
  pose: [0.4, 2.2, 0]
objects:
- name: A
  pose: [1.0, 1.0, 0]
robot: .inf
