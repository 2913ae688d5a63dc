name: fine-route
description: >-
  Held out for the inference (not a paper experiment): the layout of experiment 1 with
  the robot in PIA mode and no sign. Every route is fine, so whatever the person pushes,
  nothing should be inferred.
arena: {width: 7.8, height: 5.7}
obstacles:
  - {type: rectangle, center: [2.6, 4.2], size: [1.0, 1.0]}
  - {type: rectangle, center: [5.2, 1.4], size: [1.0, 1.0]}
start: {robot: [0.85, 0.75, 0.0], formation: side_by_side}
goal: [6.6, 4.1]
buttons_enabled: false
robot_mode: pia
time_limit_s: 60
