# §2.1: "If significant forces or torques are present, the additional input fd to the ideal
# robot has to be used": pressing the hub with 1 kN (instead of 100 N) on a servo of finite
# stiffness. A PD joint servo (no integrator, as with the drives' position loops alone) turns
# the contact torque Jᵀ f into a static joint error, so the robot stands short of x_d and the
# force falls short of f_d. With force_feedforward the desired force travels with the segment
# and the robot adds τcd = Jᵀ fd to its torques (disturbance rejection, not a reference).
# The §5 sensor carries 1 kN along tcp z at 0.95 mm of its ±2 mm and 9.7 mrad of its ±35 mrad
# (the lever arm); the run reports any saturated reading.
extends: pressing.yaml
name: section2_feedforward
description: Pressing with 1 kN on a PD servo, with the force feed-forward of §2.1.

robot:
  servo:
    type: pd                         # finite static stiffness Kp = M ω² per joint
    bandwidth: 12.0                  # Hz, as the paper experiments' servo
    damping_ratio: 1.0
    feedforward: true                # RNEA of the commanded motion (the model knows the payload)

controller:
  desired_wrench: [0.0, 0.0, 1000.0, 0.0, 0.0, 0.0]  # 1 kN along tcp z: wheel nuts pressed home
  force_ramp_time: 1.0               # s: ten times the force, twice the ramp of the paper's
  force_feedforward: true            # §2.1: fd and τcd = Jᵀ fd to the robot

task:
  duration: 5.0                      # s: contact 0.66 s, ramp to 1.66 s, 3.3 s of hold
