# expect: a bar of 0.3 m is too short to carry
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
params: {geometry: {bar_length_m: 0.3}}
