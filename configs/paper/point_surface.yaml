# Paper §6, Fig. 9/10: the robot presses the screws of its heavy end-effector against the wheel
# hub and misses the threaded holes, so the tool tip is in real point-surface contact.
#
# Axis convention (paper §5, footnote 5): the sensor's main axis is x and points down along the
# hanging tool; the tool presses along the sensor/tcp z axis (horizontally, into the hub); the
# tilt β of Fig. 10 is the rotation about y. Units are SI (m, rad, N, N m, kg, s).
name: point_surface
description: Pressing against the wheel hub, missing the threaded holes (paper Fig. 9/10).
seed: 1

robot:
  urdf: ../robots/kr210_r2700.urdf   # KR 210 R2700-class arm (kinematics from KUKA's data sheet)
  flange_frame: flange
  mode: servo                        # finite-bandwidth joint servo, not an ideal robot
  servo:
    type: pid                        # integrating position loop: no static error under load
    bandwidth: 12.0                  # Hz: a stiff industrial position loop (5-20 Hz typical)
    feedforward: true                # the robot controller knows its payload (RNEA)
  # Reflected rotor inertia J_m·n² of the drives (not in a URDF): 2-4 kW servo motors behind
  # gears of ratio 100-200. At the wrist it dominates the link inertia, as on real robots.
  armature: [60.0, 60.0, 30.0, 3.0, 3.0, 2.0]
  ik_seed: [0.0, 0.3, 0.4, 0.0, 0.87, 0.0]   # elbow up, flange facing down (tool hangs, Fig. 1)

tool:
  mass: 60.0                         # kg: five power screwdrivers on a frame, "heavy" (Fig. 1, 8)
  center_of_mass: [0.22, 0.0, 0.08]  # m: 22 cm below the sensor, a little toward the hub
  inertia: [1.81, 1.41, 1.625, 0.0, 0.0, 0.0]  # kg m²: a 0.35 x 0.45 x 0.40 m box of 60 kg
  tcp_offset: [0.35, 0.0, 0.20]      # d = ˢp_a: screw tip 35 cm down, 20 cm ahead (dy = 0, §4.1)
  tcp_rotation: [0.0, 0.0, 0.0]      # ˢR_a = I, as the paper's §4 assumes (footnote 3)

sensor:
  flange_to_sensor:                  # ᶠT_s: sensor 8 cm below the flange, its x on the flange z
    position: [0.0, 0.0, 0.08]
    rotvec: [0.0, -1.5707963267948966, 0.0]
  # The §5 large-scale sensor, computed from its design spec on load (fcctl design-sensor):
  # 2 x 3 springs on r = 0.2 m, sx = 3.0e5 N/m (1/6 of 3.6 kN at the 2 mm range, eq. 31),
  # syz = 1.5e5 N/m, in parallel with two measurement units in series (300 N/mm and 7 N m/°
  # each): stiffness diag(1.95e6, 1.05e6, 1.05e6 N/m, 3.643e4, 3.629e4, 3.629e4 N m/rad),
  # range ±2 mm, ±2° (twice one unit). A 100 N push with the 0.35 m lever tilts the sensor by
  # about 1 mrad, as in §6.
  design: ../sensors/large_scale_2x3.yaml
  damping_diagonal: [1000.0, 800.0, 800.0, 30.0, 40.0, 40.0]  # elastomer springs: ζ ≈ 0.05
  noise_std: [1.0e-6, 1.0e-6, 1.0e-6, 1.0e-5, 1.0e-5, 1.0e-5]  # 1 µm, 10 µrad deflection noise
  bias: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  quantization: [0.5e-6, 0.5e-6, 0.5e-6, 5.0e-6, 5.0e-6, 5.0e-6]
  latency: 0.0                       # s: read in the same interface cycle
  housing_mass: 25.0                 # kg: steel flanges, springs and the two units

contact:
  type: point_surface                # the screws touch the hub face between the holes
  stiffness: 1.0e7                   # N/m: steel screw tip on the cast hub
  damping: 2000.0                    # N s/m
  friction:
    # "Small friction" (§4): a greased, painted hub. With the per-axis compliance model the
    # sliding friction μ f_n enters the reading of the normal force through the unmodelled
    # lever coupling (c_zx = -d_x d_z c_β): in stage 4.2 the force is about 0.5 % high per
    # 0.01 of μ (+2.7 % at 0.05, +5 % at 0.1), which the friction sweep in configs/sweeps shows.
    coefficient: 0.05                # CALIBRATED: small enough that the tcp slides (Fig. 9's x)
    stick_stiffness: 2.0e6           # N/m: micro-slip before sliding
    stick_damping: 2000.0
  object:
    offset: {position: [0.0, 0.0, 0.0], rotvec: [0.0, 0.0, 0.0]}  # hub face at the goal pose
    stiffness: 2.0e6                 # N/m: the car body yields on its suspension (§6)
    damping: 3000.0
    mass: 300.0                      # kg: share of the car body moving with the hub

interface:
  period: 0.010                      # T0 = 10 ms (§1, §2)
  latency_cycles: 1                  # a segment is used one cycle after it was computed
  horizon_cycles: 8                  # predictive segment of 80 ms, several servo time constants

controller:
  desired_wrench: [0.0, 0.0, 100.0, 0.0, 0.0, 0.0]  # press 100 N along tcp z, no torque
  compliance_model: tcp_diagonal     # CALIBRATED: (5)-(6) per axis at the tcp; gives Fig. 9/10
                                     # (paper-notes.md: the literal model presses 0.22 f_d)
  contact_model: full                # (7) upper row: all 6 DOF taken from the sensor
  filter_time_constant: 0.15         # CALIBRATED: s, smoothing of the desired pose; sets the
                                     # none-stage drift rate, tilt / τ (Fig. 10: tens of mrad)
  contact_threshold: 20.0            # N: end of the approach
  force_ramp_time: 0.5               # s: from touch to the full desired force
  force_feedforward: false           # 100 N is far below the robot's loads (§2.1)
  stage: none                        # no compensation: the drift of §4 shows
  tare:
    duration: 0.2                    # s: average the tool weight while the robot stands still
    gravity_model: true

task:
  duration: 12.0                     # s: the time axis of Fig. 9-12
  goal_pose:                         # programmed tcp pose at the hub, world frame
    position: [1.85, 0.0, 0.45]
    rotvec: [0.0, 1.5707963267948966, 0.0]   # tcp x down, tcp z toward the hub (world +x)
  approach:
    distance: 0.003                  # m: start 3 mm before the hub
    speed: 0.01                      # m/s: slow approach
    overtravel: 0.005                # m: the path would go 5 mm into the hub

plant:
  step: 0.001                        # s: 1 kHz servo and plant step
  substeps: 1
  gravity: [0.0, 0.0, -9.81]

logging:
  plant_decimation: 1                # keep every plant sample
