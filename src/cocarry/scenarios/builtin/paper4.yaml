name: paper4
description: >-
  Experiment 4, the same hidden forbidden route with the handle's buttons enabled: the
  person can tell the robot that the route is not allowed.
arena: {width: 7.8, height: 5.7}
obstacles:
  - {type: rectangle, center: [3.9, 2.85], size: [1.4, 0.9]}
start: {robot: [1.3, 2.0, 0.0], formation: side_by_side}
goal: [6.6, 2.65]
signs:
  - position: [3.25, 2.3]
    sight_range: 1.6
    forbidden: {type: rectangle, center: [3.9, 1.2], size: [1.4, 2.4]}
buttons_enabled: true
robot_mode: pia
time_limit_s: 90
