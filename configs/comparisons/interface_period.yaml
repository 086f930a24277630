# §2's claim: "computing a desired pose is advantageous with respect to direct feedback of
# sensor values to motion increments, because the sensor interface is usually sampled less
# often than the internal position controllers". Both approaches on the same plant and task
# (pressing 100 N on the hub of a car body on its suspension), with the compliant §5 sensor
# and with a stiff one, over interface periods T0 = 2 ... 20 ms (one cycle of latency each).
#
#   fcctl compare configs/comparisons/interface_period.yaml --out runs/interface_period --plot
#
# 4 variants x 8 periods = 32 runs of 4 s.
name: interface_period
description: Predictive interface against direct sensor control over T0 (§2)
base: ../section2/pressing.yaml
variants:
  - name: predictive, compliant sensor
    label: predictive (desired pose + segment), compliant sensor
  - name: direct, compliant sensor
    label: direct (PI increments), compliant sensor
    config: ../section2/direct.yaml
  - name: predictive, stiff sensor
    label: predictive, stiff sensor (50 ×)
    config: ../section2/stiff_sensor.yaml
  - name: direct, stiff sensor
    label: direct, stiff sensor (50 ×)
    config: ../section2/direct_stiff_sensor.yaml
axis:
  path: interface.period
  label: interface period T0 [ms]
  values: [0.002, 0.004, 0.006, 0.008, 0.010, 0.012, 0.016, 0.020]
  scale: 1000.0
  unit: ms
metrics:
  - force_error_rms_N              # RMS of f − f_d in the hold (from 1 s after the ramp)
  - force_error_rms_contact_N      # RMS of f − f_d(t) from contact on (ramp included)
  - overshoot                      # largest force / desired − 1 (at contact: the impact)
  - overshoot_after_ramp           # the same of the 10 ms average after the ramp (the controller's)
  - settling_time_s                # from contact until within ±5 % for good
  - peak_normal_force_N
contrasts:   # overshoot_after_ramp left out: a force that never reaches f_d has a negative one
  - name: compliant sensor
    a: predictive, compliant sensor
    b: direct, compliant sensor
    metrics: &compared
      [force_error_rms_N, force_error_rms_contact_N, overshoot, settling_time_s, peak_normal_force_N]
  - name: stiff sensor
    a: predictive, stiff sensor
    b: direct, stiff sensor
    metrics: *compared
keep: runs
figures:
  time_series: [normal_force]
  time_series_at: 0.010
  time_window: [0.5, 2.5]
