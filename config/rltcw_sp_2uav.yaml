# The 2-UAV RLTCW-SP networks shipped as uav_nav_policy/models/rltcw_sp_2uav.pt.
# Paper values: networks (64, 32, 16) and (32, 16, 8), Adam, batch 200, L2 1e-4.
# Our choices (docs/results_notes.md says why): the value network learns a bounded correction to
# the straight-line value (so no ORCA imitation step), a target network, Adam 1e-3 for the value
# (CrowdNav/RGL), gamma 0.95 per second (the paper default of RewardConfig), TD(lambda = 0.5) targets, the stuck limit a truncation,
# R_s projected to the next check instant and R_c over a 1 s hold of each candidate (CADRL).
# D_w starts with a no-fading SINR survey of the paper world and 60 layout-family members
# (docs/results_notes.md section 7), so the SINR network reads coverage from geometry, not one layout.
seed: 0
scenario: paper
variant: rltcw-sp
agents: 2
episodes: 40
cases_per_episode: 50
warmup_cases: 200
sinr_warmup_epochs: 20
epsilon_start: 0.05
epsilon_end: 0.01
epsilon_decay_episodes: 30
replay_capacity: 100000
sinr_capacity: 400000
sinr_survey_points: 90000
sinr_survey_members: 60
batch_size: 200
learning_rate: 0.001
sinr_learning_rate: 0.01
weight_decay: 0.0001
value_updates: 200
sinr_updates: 100
target_update_every: 1
validate_every: 5
validation_cases: 200
checkpoint_every: 5
td_lambda: 0.5
project_to_check: true
collision_horizon_s: 1.0
reward:
  gamma_per_s: 0.95
