# Free space: no object. After the tare the controller commands no force; a fast programmed
# motion (20 mm in 0.15 s, minimum jerk, peak acceleration ≈ 5 m/s²) makes the heavy tool
# ring on the compliant sensor at its natural frequencies (~13 Hz tilt, ~20 Hz translation).
extends: ../paper/point_surface.yaml
name: free_space
description: Tare, then a fast free-space move that excites the tool's oscillation.

contact:
  type: none

task:
  duration: 3.0
  approach:
    start: 2.5                       # s: contact detection armed only after the move rang out
    distance: 0.0
    overtravel: 0.0
  moves:
    - {start: 0.5, duration: 0.15, displacement: [0.0, 0.02, 0.0, 0.0, 0.0, 0.0]}
