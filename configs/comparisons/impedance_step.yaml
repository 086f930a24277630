# §2.2: "If, instead of explicit force control, a compromise between a force error and a
# deviation from the programmed path is desired, the desired values xd and fd have to be
# adapted." Contour following over a 0.5 mm step (configs/section2/contour_step.yaml) with
# K, D, M of the pressing direction z varied (the other DOFs K = 1, D = M = 0: explicit):
# force error against path deviation. K = 1, D = M = 0 is explicit force control exactly.
#
#   fcctl compare configs/comparisons/impedance_step.yaml --out runs/impedance_step --plot
#
# 9 variants, runs of 6 s.
name: impedance_step
description: K, D, M trade force error against path deviation over a surface step (§2.2)
base: ../section2/contour_step.yaml
variants:
  - name: explicit
    label: explicit force control (no adaptation)
  - name: K=1
    label: K = 1, D = M = 0 (explicit, through eq. (1)-(3))
    overrides: {controller.impedance.enabled: true}
  - name: K=1 D=0.05
    label: K = 1, D = 0.05 s
    overrides: {controller.impedance.enabled: true, controller.impedance.damping: [0, 0, 0.05, 0, 0, 0]}
  - name: K=1 D=0.2
    label: K = 1, D = 0.2 s
    overrides: {controller.impedance.enabled: true, controller.impedance.damping: [0, 0, 0.2, 0, 0, 0]}
  - name: K=1 M=0.01
    label: K = 1, M = 0.01 s²
    overrides: {controller.impedance.enabled: true, controller.impedance.inertia: [0, 0, 0.01, 0, 0, 0]}
  - name: K=1 D=0.1 M=0.01
    label: K = 1, D = 0.1 s, M = 0.01 s²
    overrides:
      controller.impedance.enabled: true
      controller.impedance.damping: [0, 0, 0.1, 0, 0, 0]
      controller.impedance.inertia: [0, 0, 0.01, 0, 0, 0]
  - name: K=1.5
    label: K = 1.5
    overrides: {controller.impedance.enabled: true, controller.impedance.stiffness: [1, 1, 1.5, 1, 1, 1]}
  - name: K=3
    label: K = 3
    overrides: {controller.impedance.enabled: true, controller.impedance.stiffness: [1, 1, 3, 1, 1, 1]}
  - name: K=3 D=0.2
    label: K = 3, D = 0.2 s
    overrides:
      controller.impedance.enabled: true
      controller.impedance.stiffness: [1, 1, 3, 1, 1, 1]
      controller.impedance.damping: [0, 0, 0.2, 0, 0, 0]
metrics:
  - force_error_rms_N              # over the hold, i.e. the whole contour
  - force_error_max_N
  - path_deviation_rms_mm          # x_a − x_r along z over the hold
  - path_deviation_max_mm
  - impedance_force_bias           # adapted f_d / nominal − 1, last 2 s
keep: runs
figures:
  time_series: [modification, normal_force]
  time_window: [2.0, 6.0]
  tradeoff: [path_deviation_rms_mm, force_error_rms_N]
