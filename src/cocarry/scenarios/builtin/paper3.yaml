name: paper3
description: >-
  Experiment 3, a hidden forbidden route without buttons: the shortest way to the goal
  runs below the block, past a sign only the person can read; they must make the robot
  take the route above with their own strength.
arena: {width: 7.8, height: 5.7}
obstacles:
  - {type: rectangle, center: [3.9, 2.85], size: [1.4, 0.9]}
start: {robot: [1.3, 2.0, 0.0], formation: side_by_side}
goal: [6.6, 2.65]
signs:
  - position: [3.25, 2.3]
    sight_range: 1.6
    forbidden: {type: rectangle, center: [3.9, 1.2], size: [1.4, 2.4]}
buttons_enabled: false
robot_mode: pia
time_limit_s: 90
