# Why point-surface contact must be detected (paper §4): with all six DOF taken from the
# sensor, an offset of the reading in the rotation ˢR_s' or in a lateral component of ˢp_s'
# turns into a drift of the desired pose. The offset here appears after the tare (the zero
# drifting with temperature, or hysteresis of the elastomer springs under load), so the tare
# cannot remove it.
# The controller uses the full 6×6 tcp compliance, which predicts the lever-arm coupling: the
# evasive motion of Fig. 9/10 is absent, and what drifts in stage `none` is due to the offset
# alone. Stages 4.2-4.4 detect the point-surface contact and do not drift. Both offsets are
# inside the detection bands (φ1 = 0.2 mrad, x1 = 20 µm): a larger one is read as a torque or
# a lateral force, which is what it then looks like.
extends: ../paper/point_surface.yaml
name: sensor_bias
description: A post-tare offset of the reading drifts the pose without detection (§4).

sensor:
  bias: [5.0e-6, 0.0, 0.0, 0.0, 1.0e-4, 0.0]  # 5 µm along x (lateral), 0.1 mrad about y
  bias_onset: 1.0                            # s: after the tare, while in contact

controller:
  compliance_model: tcp_coupled
