# expect: obstacles[0].center[1] (line 7): -50000 m is beyond any arena
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
obstacles:
  - {type: circle, center: [2.5, -5e4], radius: 0.3}
