# §2 base: the paper's pressing task (point-surface contact on the wheel hub, the car body on
# its suspension, the §5 compliant sensor), with the controller in its point-surface form so
# that nothing drifts (§4 is not what §2 is about):
# - (8)-(9): the position from the sensor, the orientation from the reference;
# - the full 6×6 tcp compliance: the lever-arm coupling of the push is predicted (no evasive
#   sliding in x, no force bias), see fcctl/control/compliance.py.
# The predictive segment is given in servo time constants, so that it covers the same robot
# dynamics at every interface period T0 (2 ... 20 ms in the comparisons).
extends: ../paper/point_surface.yaml
name: section2_pressing
description: Pressing on the hub, point-surface form of the controller (§2 base).

interface:
  period: 0.010                      # T0 = 10 ms (§1, §2); the comparisons sweep it
  latency_cycles: 1                  # a segment is used one cycle after it was computed
  horizon_time_constants: 6.0        # 6 τ = 80 ms with τ = 1/(2π 12 Hz): several time constants

controller:
  contact_model: point_surface       # (8)-(9): the orientation is not measurable here
  compliance_model: tcp_coupled      # lever arm predicted: no drift, no bias of the force

task:
  duration: 4.0                      # s: contact at 0.66 s, ramp to 1.16 s, 2.8 s of hold
