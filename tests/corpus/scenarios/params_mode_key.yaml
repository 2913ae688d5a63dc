# expect: params.mode (line 6): the robot's mode is a scenario's robot_mode, not params.mode
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
params: {mode: slave}
