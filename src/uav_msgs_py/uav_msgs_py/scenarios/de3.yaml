# DE3: another deployment never used in training (the paper's Fig. 5c).
extends: paper
name: de3
description: 12 GBSs on a shifted 4 x 3 grid with a larger jitter from another seed.
gbs:
  grid: {rows: 3, cols: 4, spacing_m: 100.0, origin_xy: [45.0, 55.0], jitter_m: 40.0, seed: 2021}
