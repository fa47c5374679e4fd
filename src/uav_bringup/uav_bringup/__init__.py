"""Bringup of the stack: the launch plan shared by ``launch_sim.sh`` and ``launch/sim.launch.py``."""
