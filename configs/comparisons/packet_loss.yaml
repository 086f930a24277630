# §2, the interface: force error against the share of lost packets, for the predictive
# interface with a segment of 6 and of 2 servo time constants (80 and 30 ms), and for direct
# control, whose robot holds its last target when a packet is lost. Every run also has the
# 60 ms outage at 1.5 s of configs/section2/packet_loss.yaml.
#
#   fcctl compare configs/comparisons/packet_loss.yaml --out runs/packet_loss --plot
#
# 3 variants x 5 loss shares = 15 runs of 4 s.
name: packet_loss
description: Force error against lost packets, predictive segment against direct control (§2)
base: ../section2/packet_loss.yaml
overrides:
  interface.packets.late_probability: 0.0   # losses only: one thing at a time
variants:
  - name: predictive 6 tau
    label: predictive, segment of 6 τ (80 ms)
  - name: predictive 2 tau
    label: predictive, segment of 2 τ (30 ms)
    overrides: {interface.horizon_time_constants: 2.0}
  - name: direct
    label: direct (PI increments, target held)
    overrides:
      controller.type: direct
      controller.direct.contact_stiffness: 2.02e5
axis:
  path: interface.packets.loss_probability
  label: share of lost packets [-]
  values: [0.0, 0.05, 0.1, 0.2, 0.3]
metrics:
  - force_error_rms_N
  - force_error_max_N
  - interface.packets_lost
  - interface.starved_ticks
contrasts:                         # on the force; the counts are what they are
  - name: predictive vs direct
    a: predictive 6 tau
    b: direct
    metrics: [force_error_rms_N, force_error_max_N]
  - name: segment length
    a: predictive 6 tau
    b: predictive 2 tau
    metrics: [force_error_rms_N, force_error_max_N]
keep: runs
figures:
  time_series: [interface, normal_force]
  time_series_at: 0.2
  time_window: [1.2, 2.2]
