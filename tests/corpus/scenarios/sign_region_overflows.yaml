# expect: signs[0].forbidden.radius (line 7): 1e+300 m is beyond any arena
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
signs:
  - {position: [1.0, 1.0], forbidden: {type: circle, center: [3.0, 2.0], radius: 1e300}}
