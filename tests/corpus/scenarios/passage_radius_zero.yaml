# expect: Input should be greater than 0
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
passages:
  - {region: {type: circle, center: [3.0, 2.0], radius: 0}}
