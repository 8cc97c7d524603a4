goals:
- &id001
  name: A
  pose: [0.4, 2.2, 0]
- *id001
- *id001
- *id001
name: needs-prerelocation
objects:
- name: A
  pose: [1.0, 1.0, 0]
robot:
  start: [1.0, 0.3, 90 deg]
workspace: {height: -1, width: 2.0}
