# Section VI-D: UAVs at 100 m; coverage shrinks (larger path loss, smaller antenna gains).
extends: paper
name: h100
description: The paper deployment with UAVs at H_V = 100 m (Section VI-D, at its T_s = -4 dB).
radio:
  sinr_threshold_db: -4.0   # Section VI-D's threshold
uav:
  altitude_m: 100.0
