# expect: inside obstacles[0] (the 1st obstacle)
name: corpus
arena: {width: 5.0, height: 4.0}
obstacles:
  - {type: rectangle, center: [2.5, 2.0], size: [0.4, 0.4]}
start: {robot: [0.6, 0.6, 0.0]}
goal: [2.5, 2.0]
