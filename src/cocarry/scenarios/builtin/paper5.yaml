name: paper5
description: >-
  Experiment 5, a narrow passage on the shortest route: a wall crosses the arena with a
  1.1 m gap on the straight line, which the pair can only cross in line, and a wide
  opening far above. The person can ask for the narrow passage with the handle.
arena: {width: 7.8, height: 5.7}
obstacles:
  - {type: rectangle, center: [3.9, 0.725], size: [0.2, 1.45]}
  - {type: rectangle, center: [3.9, 2.925], size: [0.2, 0.75]}
start: {robot: [1.3, 1.25, 0.0], formation: side_by_side}
goal: [6.6, 2.0]
passages:
  - region: {type: rectangle, center: [3.9, 2.0], size: [0.2, 1.1]}
buttons_enabled: true
robot_mode: pia
time_limit_s: 90
