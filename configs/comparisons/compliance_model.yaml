# Which compliance the controller assumes (controller.compliance_model, paper §3 and §4): the
# four models on the point-surface experiment without compensation (stage none), over the
# lever arm d_x from the sensor centre to the tcp (tool.tcp_offset.0; 0.35 m is the shipped
# tool). The table of docs/paper-notes.md ("Which compliance the controller assumes") is its
# column at 0.35 m. What to expect, from the statics (tests/experiment/test_mechanisms.py):
# `paper` (the sensor's own c_z, no lever arm) presses f_d c_z / (c_z + c_β d_x²), which falls
# with the lever; `tcp_diagonal` presses f_d and drifts in β and x (the paper's Fig. 9/10);
# `tcp_decoupled` predicts the translational coupling (no x drift) but drifts in β;
# `tcp_coupled` predicts the tilt the push causes and drifts in neither.
#
#   fcctl compare configs/comparisons/compliance_model.yaml --out runs/compliance_model --plot
#
# 4 variants x 3 lever arms = 12 runs of 12 s.
name: compliance_model
description: Force and drifts of the four assumed compliances over the lever arm (§3, §4)
base: ../paper/point_surface.yaml
overrides: {controller.stage: none}
variants:
  - name: paper
    label: paper, (5)-(6) with the sensor's own compliances
    overrides: {controller.compliance_model: paper}
  - name: tcp_diagonal
    label: tcp_diagonal, per-axis tcp compliances (shipped)
  - name: tcp_decoupled
    label: tcp_decoupled, translational and rotational blocks at the tcp
    overrides: {controller.compliance_model: tcp_decoupled}
  - name: tcp_coupled
    label: tcp_coupled, the full 6x6 tcp compliance
    overrides: {controller.compliance_model: tcp_coupled}
axis:
  path: tool.tcp_offset.0
  label: lever arm d_x, sensor centre to tcp [mm]
  values: [0.10, 0.20, 0.35]
  scale: 1000
  unit: mm
metrics:
  - normal_force_final_mean_N      # last 2 s
  - normal_force_final_error       # (f − f_d) / f_d, last 2 s
  - desired_beta_drift_mrad        # β_d over the hold
  - desired_x_drift_mm             # x_d over the hold
contrasts:
  - name: per-axis against full tcp compliance
    a: tcp_coupled
    b: tcp_diagonal
keep: metrics
