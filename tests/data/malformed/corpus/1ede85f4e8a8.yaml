goals:
- name: A
  pose: [1.0, 4.2, 0]
- name: B
  pose: [1.0, .inf, 0]
name: blocked-push
objects:
- name: A
  pose: [1.0, 1.4, 0]
- name: B
  pose: [1.0, 2.6, 0]
robot:
  start: [1.0, 4.8, -90 deg]
workspace: {height: 5.2, width: 2.0}
