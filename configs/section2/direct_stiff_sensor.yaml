# Direct sensor control with the stiff sensor: the same tuning rule as direct.yaml; the
# stiffness from command to force is now the car body's: 1 / (4.35e-6 / 50 + 5e-7 + 1e-7)
# = 1.456e6 N/m (the sensor's own compliance is a seventh of it).
extends: stiff_sensor.yaml
name: section2_direct_stiff_sensor
description: Direct PI force control with motion increments, stiff sensor.

controller:
  type: direct
  stage: none
  direct:
    axes: [z]
    execution: hold
    contact_stiffness: 1.456e6       # N/m: sensor (with lever arm) in series with the car body
    phase_margin: 45.0
    zero_ratio: 0.25
    resonance_fraction: 0.125        # the stiff tool's lowest mode is 84 Hz: the delay rules
