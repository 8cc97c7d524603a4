objects:
goals:
  - {na