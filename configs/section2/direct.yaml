# Direct sensor control (the baseline of §2) on the §2 pressing task: every T0 the force
# error along tcp z becomes a motion increment, x_cmd(k+1) = x_cmd(k) + kp e + ki Σe, sent as
# a single target (no prediction). The gains are tuned by the rule of fcctl/control/direct.py:
# phase margin 45° against the delay of interface and servo, crossover at most 1/8 of the
# tool's lowest mode on the sensor (12 Hz: 9.4 rad/s), PI zero at 1/4 of the crossover.
extends: pressing.yaml
name: section2_direct
description: Direct PI force control with motion increments, compliant sensor.

controller:
  type: direct
  stage: none                        # §4 revises a desired pose; there is none here
  direct:
    axes: [z]                        # the pressing direction; x, y and the orientation hold x_r
    execution: hold                  # each target reached at rest: no prediction at all
    # k from command to force: the tcp compliance along z (sensor with its lever arm,
    # 4.35e-6 m/N) in series with the car body (suspension 2e6 N/m, contact 1e7 N/m):
    # 1 / (4.35e-6 + 5e-7 + 1e-7) = 2.02e5 N/m.
    contact_stiffness: 2.02e5
    phase_margin: 45.0               # deg
    zero_ratio: 0.25                 # PI zero at ω_c / 4 (costs 14° of phase)
    resonance_fraction: 0.125        # ω_c ≤ ω₁ / 8: the loop senses the tool's ringing
