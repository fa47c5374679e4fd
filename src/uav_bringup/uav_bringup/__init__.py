"""Bringup of the stack: the launch plan, the ``uav-launch`` launcher that runs it, and the
launch file ``launch/sim.launch.py`` built from the same plan."""
