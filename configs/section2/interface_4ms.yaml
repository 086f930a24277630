# The paper's point-surface experiment on a 4 ms interface (§1: "an interface, which is
# sampled every 10 ms, or even less often"; faster robot interfaces exist, e.g. 4 ms).
# The segment is given in servo time constants, so that it still covers 80 ms of motion
# (20 cycles of 4 ms); the smoothing of the desired pose is in seconds and does not change.
extends: ../paper/point_surface.yaml
name: point_surface_4ms
description: The paper's pressing experiment with T0 = 4 ms.

interface:
  period: 0.004                      # T0 = 4 ms
  latency_cycles: 1                  # one cycle: 4 ms
  horizon_time_constants: 6.0        # 6 τ = 80 ms = 20 cycles
