# expect: robot_mode (line 6): Input should be 'pia', 'teacher' or 'slave'
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
<<: {robot_mode: boss}
