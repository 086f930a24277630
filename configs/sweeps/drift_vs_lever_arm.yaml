# Drift of the desired pose in point-surface contact (paper §4, Fig. 9/10) against the lever
# arm: the x component of d = ˢp_a, the distance along the sensor's main axis from the sensor
# to the screw tip (0.35 m in the shipped experiment). A longer tool turns a tangential contact
# force into a larger torque at the sensor, which is what §4.1 detects and §4.2-4.4 compensate.
#
#   fcctl sweep configs/sweeps/drift_vs_lever_arm.yaml --out runs/drift_vs_lever_arm
#
# 7 lever arms x 3 seeds (sensor noise) x 4 stages = 84 runs of the 12 s experiment.
name: drift_vs_lever_arm
description: Drift of each compensation stage against the lever arm dx (point-surface).
base: ../paper/point_surface.yaml
stages: [none, "4.2", "4.3", "4.4"]
axes:
  - path: tool.tcp_offset.0
    label: lever arm dx [m] (sensor to tcp along the main axis x)
    range: {start: 0.2, stop: 0.5, step: 0.05}
seeds: 3
metrics:
  - desired_beta_drift_mrad
  - desired_x_drift_mm
  - normal_force_final_error
keep: metrics
