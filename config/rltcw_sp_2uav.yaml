# The 2-UAV RLTCW-SP networks shipped as uav_nav_policy/models/rltcw_sp_2uav.pt.
# Paper values: Adam, learning rate 0.01, batch 200, L2 1e-4, epsilon 0.5 -> 0.1, replay 30,000.
seed: 0
scenario: paper
variant: rltcw-sp
agents: 2
episodes: 300
cases_per_episode: 50
demo_cases: 400
demo_epochs: 30
epsilon_start: 0.5
epsilon_end: 0.1
epsilon_decay_episodes: 200
replay_capacity: 30000
sinr_capacity: 100000
batch_size: 200
learning_rate: 0.01
weight_decay: 0.0001
value_updates: 50
sinr_updates: 50
validate_every: 10
validation_cases: 100
checkpoint_every: 10
randomise_gbs: false
