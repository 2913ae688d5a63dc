# expect: map
name: corpus
map: .
obstacles:
  - {type: rectangle, center: [2.5, 2.0], size: [0.4, 0.4]}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
