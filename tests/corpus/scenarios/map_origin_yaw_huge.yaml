# expect: the yaw 1e+308 is more than a full turn
name: corpus
map: ../maps/origin_yaw_huge.yaml
obstacles:
  - {type: rectangle, center: [2.5, 2.0], size: [0.4, 0.4]}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
