# expect: 200 m is more than twice the arena's 9.7 m diagonal: in metres?
name: sight
arena: {width: 7.8, height: 5.7}
start: {robot: [1.3, 2.0, 0]}
goal: [6.6, 2.65]
signs:
  - position: [3.25, 2.3]
    sight_range: 200
    forbidden: {type: rectangle, center: [3.9, 1.2], size: [1.4, 2.4]}
