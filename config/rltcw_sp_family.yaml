# The 2-UAV RLTCW-SP networks trained over the deployment family (issue 21): every training
# episode flies a deployment drawn from uav_cellular_model.deployments (layouts, GBS counts,
# outages, areas, radios within the issue's ranges, vehicle lags); validation stays on `paper`.
# Otherwise the same choices as config/rltcw_sp_2uav.yaml.
seed: 0
scenario: paper
variant: rltcw-sp
deployment_family: full
agents: 2
episodes: 40
cases_per_episode: 50
warmup_cases: 200
sinr_warmup_epochs: 20
epsilon_start: 0.05
epsilon_end: 0.01
epsilon_decay_episodes: 30
replay_capacity: 100000
sinr_capacity: 100000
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
