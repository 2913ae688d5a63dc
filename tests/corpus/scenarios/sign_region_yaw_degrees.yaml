# expect: signs[0].forbidden.yaw (line 7): the yaw 45 is more than a full turn: angles are in radians (45° would be 0.7854)
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
signs:
  - {position: [1.0, 1.0], forbidden: {type: rectangle, center: [3.0, 2.0], size: [0.5, 0.5], yaw: 45}}
