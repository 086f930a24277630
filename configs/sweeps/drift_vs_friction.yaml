# Drift of the desired pose in point-surface contact (paper §4, Fig. 9/10) against the Coulomb
# friction coefficient at the tool tip, for each compensation stage. The paper's §4 argues that
# with "small friction" the tcp slides and the desired pose drifts; stages 4.2-4.4 inhibit it.
#
#   fcctl sweep configs/sweeps/drift_vs_friction.yaml --out runs/drift_vs_friction
#
# 8 friction values x 3 seeds (sensor noise) x 4 stages = 96 runs of the 12 s experiment.
name: drift_vs_friction
description: Drift of each compensation stage against the friction coefficient (point-surface).
base: ../paper/point_surface.yaml
stages: [none, "4.2", "4.3", "4.4"]
axes:
  - path: contact.friction.coefficient
    label: friction coefficient μ [-]
    range: {start: 0.02, stop: 0.3, num: 8}   # from a greased face to dry steel on paint
seeds: 3
metrics:
  - desired_beta_drift_mrad      # change of the desired tilt β over the hold window
  - desired_x_drift_mm           # change of the desired vertical position x over the hold
  - normal_force_final_error     # relative error of the normal force over the last 2 s
keep: metrics
