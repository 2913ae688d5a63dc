name: cluttered
description: >-
  Held out for the inference: two staggered walls make a winding but allowed route
  (below the first, above the second), the robot in PIA mode, no sign and no buttons.
  Nothing should be inferred.
arena: {width: 7.8, height: 5.7}
obstacles:
  - {type: rectangle, center: [2.4, 4.5], size: [0.8, 2.4]}
  - {type: rectangle, center: [5.6, 1.2], size: [0.8, 2.4]}
start: {robot: [0.9, 1.3, 0.0], formation: side_by_side}
goal: [6.6, 3.8]
buttons_enabled: false
robot_mode: pia
time_limit_s: 60
