# expect: obstacles[0].colour (line 5): unknown key 'colour'
name: corpus
arena: {width: 5.0, height: 4.0}
obstacles:
  - <<: {type: rectangle, size: [0.4, 0.4], colour: red}
    center: [2.5, 2.0]
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
