# expect: bar_length_m must be a finite number > 0
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
params: {geometry: {bar_length_m: 0}}
