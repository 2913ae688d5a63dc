# expect: obstacles[1]
name: corpus
arena: {width: 5.0, height: 4.0}
obstacles:
  - {type: rectangle, center: [2.5, 2.0], size: [0.4, 0.4]}
  - {type: polygon, points: [[3, 0.5], [4, 1.5], [4, 0.5], [3, 1.5]]}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
