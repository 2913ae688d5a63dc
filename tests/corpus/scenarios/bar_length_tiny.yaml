# expect: params.geometry.bar_length_m (line 8): a bar of 0.001 m is too short to carry
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
params:
  geometry:
    bar_length_m: 1e-3
