# §2, moving objects: the conveyor of conveyor.yaml runs stop-and-go: 0.8 s moving (ramps of
# 0.25 s each included), 0.4 s standing, and again. Every speed change is what a velocity
# estimate from delayed measurements gets wrong for a while.
extends: conveyor.yaml
name: section2_conveyor_stop_and_go
description: Pressing on the hub of a car body on a stop-and-go conveyor (§2).

contact:
  object:
    conveyor:
      velocity: [0.00523, 0.09986, 0.0]
      profile: stop_and_go
      start: 2.2                     # s
      ramp_duration: 0.25            # s: speed-up and slow-down (minimum jerk)
      run_duration: 0.8              # s: moving, ramps included
      stop_duration: 0.4             # s: standing
