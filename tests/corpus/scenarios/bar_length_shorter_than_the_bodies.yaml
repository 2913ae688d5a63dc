# expect: bar_length_m (line 9): a bar of 0.4 m is too short to carry
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
params:
  geometry:
    robot_radius_m: 0.2
    bar_length_m: 0.4
