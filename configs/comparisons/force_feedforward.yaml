# §2.1: the force feed-forward fd, τcd = Jᵀ fd against the pose error a large contact force
# causes on a servo of finite stiffness (PD), over the desired force; and the integrating
# (PID) servo of the paper experiments without feed-forward, which removes the static error
# by its integrator.
#
#   fcctl compare configs/comparisons/force_feedforward.yaml --out runs/force_feedforward --plot
#
# 3 variants x 4 forces = 12 runs of 5 s.
name: force_feedforward
description: Pose and force error with and without the force feed-forward of §2.1
base: ../section2/feedforward.yaml
variants:
  - name: PD, feed-forward
    label: PD servo with fd, τcd = Jᵀ fd (§2.1)
  - name: PD, none
    label: PD servo without feed-forward
    overrides: {controller.force_feedforward: false}
  - name: PID, none
    label: PID servo (integrator) without feed-forward
    overrides: {controller.force_feedforward: false, robot.servo.type: pid}
axis:
  path: controller.desired_wrench.2
  label: desired force along tcp z [N]
  values: [100.0, 300.0, 600.0, 1000.0]
  unit: N
metrics:
  - pose_error_final_mm            # x_a − x_d along z, last 2 s
  - normal_force_final_error       # (f − f_d) / f_d, last 2 s
  - force_error_rms_N
  - saturated_readings             # the sensor must not saturate at 1 kN
contrasts:
  - name: feed-forward on a PD servo
    a: PD, feed-forward
    b: PD, none
    metrics: [pose_error_final_mm, normal_force_final_error, force_error_rms_N]
keep: runs
figures:
  time_series: [pose_error, normal_force]
  time_series_at: 1000.0
