# expect: finite number
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
obstacles:
  - {type: polygon, points: [[2.0, 2.0], [.nan, 2.0], [2.5, 3.0]]}
