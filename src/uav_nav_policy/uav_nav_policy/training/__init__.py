"""Training (never imported by the node): the trainer (Algorithm 1), rollouts, SINR pairs and refits."""
