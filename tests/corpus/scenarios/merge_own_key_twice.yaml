# expect: the key 'f_max_N' is given twice
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
params:
  force:
    <<: {f_max_N: 50.0}
    f_max_N: 40.0
    f_max_N: 30.0
