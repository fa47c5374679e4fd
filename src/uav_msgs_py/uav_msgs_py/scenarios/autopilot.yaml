# The paper deployment flown by multicopters under an autopilot's velocity loop (issue 8).
extends: paper
name: autopilot
description: The paper deployment with a first-order velocity response (tau = 0.3 s), as PX4 / ArduPilot multicopters and the MAVLink emulator fly.
uav:
  velocity_time_constant_s: 0.3   # tau: the emulator's default; a multicopter's velocity loop (assumption)
