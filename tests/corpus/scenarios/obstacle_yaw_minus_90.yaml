# expect: obstacles[1].yaw (line 6): the yaw -90 is more than a full turn
name: corpus
arena: {width: 5.0, height: 4.0}
obstacles:
  - {type: rectangle, center: [2.5, 1.0], size: [0.4, 0.4], yaw: 0.5}
  - {type: rectangle, center: [2.5, 3.0], size: [0.4, 0.4], yaw: -90}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.4]
