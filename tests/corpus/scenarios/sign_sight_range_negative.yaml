# expect: sight_range
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
signs:
  - {position: [1.0, 1.0], sight_range: -2, forbidden: {type: circle, center: [3.0, 2.0], radius: 0.5}}
