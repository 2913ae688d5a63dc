# expect: are its numbers in metres? a side is at most 1000 m
name: corpus
arena: {width: 100000.0, height: 100000.0}
obstacles:
  - {type: rectangle, center: [2.5, 2.0], size: [0.4, 0.4]}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
