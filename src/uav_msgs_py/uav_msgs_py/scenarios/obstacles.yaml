# Section VI-E: static obstacles / no-fly zones, seen by the UAVs as non-moving agents.
extends: paper
name: obstacles
description: The paper deployment with four circular no-fly zones.
obstacles:
  - {x: 150.0, y: 150.0, radius_m: 15.0}
  - {x: 250.0, y: 100.0, radius_m: 12.0}
  - {x: 250.0, y: 210.0, radius_m: 12.0}
  - {x: 330.0, y: 160.0, radius_m: 10.0}
