# The paper's point-surface experiment on a 12 ms interface (an interpolation cycle of 12 ms,
# as on older robot controllers). The segment covers the same 80 ms of motion (7 cycles:
# 6 τ rounded up to whole cycles = 84 ms).
extends: ../paper/point_surface.yaml
name: point_surface_12ms
description: The paper's pressing experiment with T0 = 12 ms.

interface:
  period: 0.012                      # T0 = 12 ms
  latency_cycles: 1                  # one cycle: 12 ms
  horizon_time_constants: 6.0        # 6 τ = 80 ms: 7 cycles (84 ms)
