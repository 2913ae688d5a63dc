# expect: passages[0].region.yaw (line 7): the yaw -100 is more than a full turn
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
passages:
  - {region: {type: rectangle, center: [3.0, 2.0], size: [0.9, 0.5], yaw: -100}}
