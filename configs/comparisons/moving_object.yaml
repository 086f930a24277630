# §2, moving objects: "With moving objects or contour following we propose extrapolation,
# preferably of the deviation of the computed desired pose from the reference pose", and
# "at least the outcome of the vision system is received time-delayed, [so] a position
# trajectory is well suited for integrating modifications". The force error while the car
# body moves, constant speed and stop-and-go, over the delay of the object measurement:
# the predictive controller with and without extrapolation, and direct control.
#
#   fcctl compare configs/comparisons/moving_object.yaml --out runs/moving_object --plot
#
# 7 variants x 4 delays = 28 runs of 5 s.
name: moving_object
description: Force error on a moving car body over the measurement delay (§2)
base: ../section2/conveyor.yaml
variants:
  - name: extrapolated, constant
    label: predictive, extrapolated (§2), constant speed
  - name: held, constant
    label: predictive, desired pose held, constant speed
    overrides: {controller.extrapolation: none}
  - name: direct, constant
    label: direct (PI increments, executed as velocity), constant speed
    overrides: &direct                # as configs/section2/direct.yaml, on the conveyor
      controller.type: direct
      controller.direct.contact_stiffness: 2.02e5
      controller.direct.execution: increment  # a moving reference, so not hold: see README
  - name: direct hold, constant
    label: direct (PI increments, each target held), constant speed
    overrides:
      controller.type: direct
      controller.direct.contact_stiffness: 2.02e5
      controller.direct.execution: hold    # no prediction at all: the robot stops every T0
  - name: extrapolated, stop-and-go
    label: predictive, extrapolated (§2), stop-and-go
    config: ../section2/conveyor_stop_and_go.yaml
  - name: held, stop-and-go
    label: predictive, desired pose held, stop-and-go
    config: ../section2/conveyor_stop_and_go.yaml
    overrides: {controller.extrapolation: none}
  - name: direct, stop-and-go
    label: direct (PI increments, executed as velocity), stop-and-go
    config: ../section2/conveyor_stop_and_go.yaml
    overrides: *direct
axis:
  path: tracking.delay
  label: delay of the object measurement [ms]
  values: [0.0, 0.02, 0.06, 0.1]
  scale: 1000.0
  unit: ms
metrics:
  - force_error_rms_N              # over the hold, i.e. the whole conveyor motion
  - force_error_max_N
  - tool_slip_mm                   # how far the tool slides on the hub while pressing
  - tracking_error_rms_mm          # the controller's object estimate against the truth
contrasts:
  - {name: extrapolation at constant speed, a: "extrapolated, constant", b: "held, constant"}
  - {name: extrapolation at stop-and-go, a: "extrapolated, stop-and-go", b: "held, stop-and-go"}
  - {name: predictive vs direct at constant speed, a: "extrapolated, constant", b: "direct, constant"}
  - {name: predictive vs direct at stop-and-go, a: "extrapolated, stop-and-go", b: "direct, stop-and-go"}
keep: runs
figures:
  time_series: [normal_force, tracking]
  time_series_at: 0.06
  time_series_variants:              # the last one drawn on top
    - held, constant
    - direct hold, constant
    - extrapolated, stop-and-go
    - extrapolated, constant
  time_window: [1.5, 5.0]
