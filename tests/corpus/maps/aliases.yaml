base: &r 0.1
resolution: *r
image: small.pgm
origin: [0.0, 0.0, 0.0]
