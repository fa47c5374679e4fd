# The multi-UAV RLTCW-SP networks shipped as uav_nav_policy/models/rltcw_sp_multi.pt: trained with
# 5 UAVs per case (each observing its J_n = 4 nearest), warm-started from the 2-UAV networks.
# Replay memory 100,000 as the paper uses beyond two agents.
seed: 1
scenario: paper
variant: rltcw-sp
agents: 5
episodes: 10
cases_per_episode: 20
demo_cases: 0
epsilon_start: 0.2
epsilon_end: 0.1
epsilon_decay_episodes: 8
replay_capacity: 100000
sinr_capacity: 100000
batch_size: 200
learning_rate: 0.01
weight_decay: 0.0001
value_updates: 50
sinr_updates: 20
validate_every: 5
validation_cases: 40
checkpoint_every: 5
randomise_gbs: false
td_lambda: 0.8
project_to_check: true
init_model: src/uav_nav_policy/uav_nav_policy/models/rltcw_sp_2uav.pt
reward:
  gamma_per_s: 0.99
  stuck: -1.0
