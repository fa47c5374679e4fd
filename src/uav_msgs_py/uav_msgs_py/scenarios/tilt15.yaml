# Section VI-D: wider, more down-tilted GBS beams; coverage shrinks further.
extends: paper
name: tilt15
description: The paper deployment with theta_tilt = 15 deg and theta_3dB = 35 deg (Section VI-D, at its T_s = -4 dB).
radio:
  sinr_threshold_db: -4.0   # Section VI-D's threshold
  tilt_deg: 15.0
  beamwidth_3db_deg: 35.0
