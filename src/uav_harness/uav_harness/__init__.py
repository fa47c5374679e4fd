"""Evaluation and training harness: sits above the simulator (uav_sim_world) and the navigator (uav_nav_policy)."""
