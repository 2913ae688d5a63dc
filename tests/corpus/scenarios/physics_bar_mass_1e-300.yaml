# expect: 1e-300 kg and 1.2 m is too stiff
name: corpus
arena: {width: 5.0, height: 4.0}
obstacles:
  - {type: rectangle, center: [2.5, 2.0], size: [0.4, 0.4]}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
sim: {bar_mass_kg: 1.0e-300}
