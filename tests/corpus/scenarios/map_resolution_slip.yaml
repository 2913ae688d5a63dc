# expect: is outside the 0.4 × 0.4 m arena; the map ../maps/resolution_centimetre.yaml is 0.4 × 0.4 m (40 × 40 cells of 0.01 m)
name: corpus
map: ../maps/resolution_centimetre.yaml
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
