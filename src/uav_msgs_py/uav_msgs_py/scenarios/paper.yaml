# The paper's Section VI setting (Wang & Gursoy), with our documented assumptions where it is silent.
# Every assumption is listed with its reason in docs/assumptions.md.
name: paper
description: 12 GBSs on a jittered 4 x 3 grid over 400 m x 300 m; H_V = 50 m, tilt 10 deg, 3 dB beam 15 deg.
area: {x_min: 0.0, x_max: 400.0, y_min: 0.0, y_max: 300.0}
radio:
  tx_power_dbw: 1.0          # P_B (paper)
  gbs_height_m: 32.0         # H_B (paper)
  tilt_deg: 10.0             # theta_tilt (paper)
  beamwidth_3db_deg: 15.0    # theta_3dB (paper)
  max_attenuation_db: 15.0   # G_m (assumption; issue 7)
  pathloss_exponent: 2.0     # alpha (assumption)
  noise_power_w: 1.0e-6      # N_s (paper)
  sinr_threshold_db: -3.0    # T_s (paper)
  margin_linear: 0.1         # the reward's "+0.1" margin, on the linear SINR scale (assumption)
  measurements: 100          # N_m fading draws per measurement (assumption)
  observed_gbs: 8            # K_n (paper)
gbs:
  grid: {rows: 3, cols: 4, spacing_m: 100.0, origin_xy: [50.0, 50.0], jitter_m: 30.0, seed: 7}
uav:
  altitude_m: 50.0           # H_V (paper)
  radius_m: 5.0              # r, body plus buffer (assumption)
  max_speed_mps: 10.0        # v_max (assumption)
  max_turn_rate_dps: 90.0    # T_r (assumption)
  comfort_margin_m: 3.0      # discomfort distance of R_c (the paper's 0.2 scaled to our radius)
  observed_neighbours: 4     # J_n (paper)
  sensing_range_m: 100.0     # neighbours farther than this are not observed (assumption)
timing:
  step_s: 0.5                # delta t (assumption)
  connectivity_window_s: 4.0 # T_t, so n_t = 8 (assumption; issue 7)
  stuck_factor: 3.0          # stuck if not arrived within 3x the straight-line time at v_max
min_start_goal_distance_m: 150.0
obstacles: []
