# The multi-UAV RLTCW-SP networks shipped as uav_nav_policy/models/rltcw_sp_multi.pt: trained with
# 5 UAVs per case (each observing its J_n = 4 nearest), warm-started from the 2-UAV networks
# (train rltcw_sp_2uav first). Replay memory 100,000 as the paper uses beyond two agents; the
# other choices as in rltcw_sp_2uav.yaml.
# D_w starts with a no-fading SINR survey of the paper world and 60 layout-family members
# (docs/results_notes.md section 7), so the SINR network reads coverage from geometry, not one layout.
seed: 1
scenario: paper
variant: rltcw-sp
agents: 5
episodes: 20
cases_per_episode: 20
epsilon_start: 0.03
epsilon_end: 0.01
epsilon_decay_episodes: 15
replay_capacity: 100000
sinr_capacity: 400000
sinr_survey_points: 90000
sinr_survey_members: 60
batch_size: 200
learning_rate: 0.001
sinr_learning_rate: 0.01
weight_decay: 0.0001
value_updates: 200
sinr_updates: 50
target_update_every: 1
validate_every: 5
validation_cases: 60
checkpoint_every: 5
td_lambda: 0.5
project_to_check: true
collision_horizon_s: 1.0
init_model: src/uav_nav_policy/uav_nav_policy/models/rltcw_sp_2uav.pt
reward:
  gamma_per_s: 0.95
