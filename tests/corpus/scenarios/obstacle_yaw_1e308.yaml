# expect: is more than a full turn
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
obstacles:
  - {type: rectangle, center: [2.5, 2.0], size: [0.4, 0.4], yaw: 1e308}
