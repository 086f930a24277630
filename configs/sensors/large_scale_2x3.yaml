# Paper §5, Fig. 7: a large compliant force-torque sensor from two small measurement units in
# series and 2 x 3 external springs on threaded studs. `fcctl design-sensor` computes it; the
# experiments of §6 (configs/paper/) use its result.
#
# Sensor frame (paper §5, footnote 5): origin at the sensor centre, the mid-plane of the moving
# flange; main axis x from the robot flange towards the hanging tool; springs parallel to x.
# 6-vectors are (x, y, z [m or N], α, β, γ [rad or N m]). Units are SI, pattern angles in degrees.
name: large_scale_2x3
description: Two 300 N / 7 N m units in series plus 2 x 3 springs on r = 0.2 m (paper §5, Fig. 7).

measurement_units:
  count: 2                           # two units in series double the range: ±2 mm, ±2° (§5)
  range: [1.0e-3, 1.0e-3, 1.0e-3, 0.017453292519943295, 0.017453292519943295, 0.017453292519943295]
                                     # ±1 mm, ±1° per unit: the SCHUNK compliant unit [13] (§5)
  rated_load: [300.0, 300.0, 300.0, 15.0, 7.0, 7.0]
                                     # N, N m: "300 N and 7 Nm (15 Nm around the main axis x)"
  # stiffness omitted: rated_load / range, i.e. 3.0e5 N/m and 859 / 401 / 401 N m/rad per unit;
  # the unit reaches its rating at its full deflection, as its data sheet states the range

springs:
  pattern:
    radius: 0.2                      # CALIBRATED: m, 3 r² sx = 36 kN m/rad, so the 35 N m of the 100 N push
                                     # at the 0.35 m lever tilts by about 1 mrad, as in §6; a
                                     # 400 mm bolt circle fits the flange of a heavy tool
    angles_deg: [90.0, 210.0, 330.0] # three studs at 120°, one on the z axis: then (35) counts
                                     # 2 springs at lever r and 4 at r cos 60° for my (eq. 35)
    rings: 2                         # each stud carries one spring on each side of the moving
                                     # flange, pre-stressed against each other by the nuts (Fig. 7)
    ring_offset: 0.01                # m: h, the springs act on the flange faces, 20 mm apart
    ring_rotation_deg: 0.0           # both springs of a stud share the stud's axis
  targets:                           # sx, syz solved from these (eq. 31-33)
    max_axial_force: 3600.0          # N: 12 x one unit's 300 N; the 589 N tool weight about 6 x,
                                     # for accelerations and impacts; 1/6 per spring at 2 mm (31)
    max_lateral_force: 1800.0        # N: half the axial, as a die spring about twice as long as
                                     # wide is laterally about half as stiff; 3 x the weight
    # max_deflection omitted: the sensor's measurable range, 2 mm (§5: "maximum deflection")
    include_units: false             # the paper sizes the springs alone; the units add 1.5e5 N/m
    max_tilt_torque: 200.0           # N m: the weight's moment in the worst orientation,
                                     # 60 kg 9.81 m/s² |c| = 138 N m, plus the 100 N push at
                                     # |d| = 0.40 m, 40 N m, with 10 % reserve
  free_length: 0.100                 # m: ISO 10243 heavy-duty die spring, 50 mm outer diameter
  preload: 0.015                     # m: installed compression; above the 11.5 mm axial travel
                                     # of a spring at full ±2 mm, ±2° plus the nut travel
  max_compression: 0.030             # m: 30 % of the free length, the catalogue limit for
                                     # long life of heavy-duty die springs

tool:
  mass: 60.0                         # kg: five power screwdrivers on a frame (§6, Fig. 8)
  center_of_mass: [0.22, 0.0, 0.08]  # m: 22 cm below the sensor, 8 cm toward the hub
  # gravity omitted: 9.81 m/s² along +x, the tool hangs below the sensor (Fig. 1)

task:
  desired_force: [0.0, 0.0, 100.0]   # N: press 100 N along z into the wheel hub (§6)
  lever_arm: [0.35, 0.0, 0.20]       # m: d, screw tip 35 cm down and 20 cm ahead (§4.1: dy = 0)
  margin: 0.2                        # keep 20 % of every range free for dynamics and drift
