# A few-episode run to check the training loop end to end (not a useful model).
seed: 0
scenario: paper
variant: rltcw-sp
agents: 2
episodes: 3
cases_per_episode: 16
warmup_cases: 40
sinr_warmup_epochs: 5
validation_cases: 20
validate_every: 1
value_updates: 20
sinr_updates: 20
