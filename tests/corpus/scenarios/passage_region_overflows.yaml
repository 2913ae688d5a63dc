# expect: passages[0].region.size[1] (line 7): 1e+250 m is beyond any arena
name: corpus
arena: {width: 5.0, height: 4.0}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
passages:
  - {region: {type: rectangle, center: [3.0, 2.0], size: [0.5, 1e250]}}
