# DE1: the training deployment with two GBSs not operational (congestion, failure, schedule).
extends: paper
name: de1
description: The paper deployment with GBSs 5 and 6 switched off (the paper's DE1).
gbs:
  switched_off: [5, 6]
