# The 2-UAV RLTCW-SP networks shipped as uav_nav_policy/models/rltcw_sp_2uav.pt.
# Paper values: networks (64, 32, 16) and (32, 16, 8), Adam, learning rate 0.01, batch 200,
# L2 1e-4, epsilon 0.5 -> 0.1, replay 30,000 (we keep 60,000 so the demonstrations are not all
# pushed out in the first episodes). Our choices (docs/results_notes.md says why): coverage-aware
# ORCA demonstrations, gamma 0.99 per second, TD(lambda = 0.8) targets, the stuck limit scored
# as a failure, and R_s projected to the next check instant.
seed: 0
scenario: paper
variant: rltcw-sp
agents: 2
episodes: 30
cases_per_episode: 50
demo_cases: 800
demo_epochs: 30
epsilon_start: 0.5
epsilon_end: 0.1
epsilon_decay_episodes: 70
replay_capacity: 60000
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
td_lambda: 0.8
project_to_check: true
reward:
  gamma_per_s: 0.99
  stuck: -1.0
demo_fraction: 0.5
