# expect: unknown parameter 'f_maks_N'
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
params:
  force:
    d_max_m: 1.2
    <<:
      f_max_N: 50.0
      f_maks_N: 3
