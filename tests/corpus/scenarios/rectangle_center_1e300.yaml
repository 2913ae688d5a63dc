# expect: obstacles[0].center[0] (line 7): 1e+300 m is beyond any arena
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
obstacles:
  - {type: rectangle, center: [1e300, 2.0], size: [0.4, 0.4]}
