# expect: this arena is 780 × 570 m: are its numbers in metres?
name: centimetres
arena: {width: 780, height: 570}
start: {robot: [130, 200, 0]}
goal: [660, 265]
