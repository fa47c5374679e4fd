# DE2: a deployment never used in training, with wide out-of-coverage zones (the paper's Fig. 5b).
extends: paper
name: de2
description: 10 GBSs around the edge and 2 in the middle, leaving two wide uncovered zones west and east of centre (the paper's DE2).
gbs:
  grid: null
  positions:
    - [40.0, 40.0]
    - [140.0, 35.0]
    - [260.0, 35.0]
    - [360.0, 40.0]
    - [365.0, 150.0]
    - [360.0, 260.0]
    - [260.0, 265.0]
    - [140.0, 265.0]
    - [40.0, 260.0]
    - [35.0, 150.0]
    - [200.0, 100.0]
    - [200.0, 200.0]
