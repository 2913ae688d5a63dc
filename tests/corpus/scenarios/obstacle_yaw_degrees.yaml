# expect: obstacles[0].yaw (line 5): the yaw 30 is more than a full turn: angles are in radians (30° would be 0.5236)
name: corpus
arena: {width: 5.0, height: 4.0}
obstacles:
  - {type: rectangle, center: [2.5, 2.0], size: [0.4, 0.4], yaw: 30}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
