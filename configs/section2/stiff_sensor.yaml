# The §2 pressing task with a stiff force-torque sensor instead of the compliant §5 design:
# 50 times stiffer (a strain-gauge sensor of the same force range), so its range is 1/50 of
# the deflection (±40 µm, ±0.04°: the same ±2100 N / ±1270 N m), and so are its noise and
# resolution (the same ~1 N of force noise). The tool then rings at √50 ≈ 7 times the
# frequencies (85-330 Hz): the plant is integrated with 4 sub-steps (0.25 ms).
# Damping scaled by √50 keeps the modal damping ratio (ζ ≈ 0.05, structural).
extends: pressing.yaml
name: section2_stiff_sensor
description: Pressing on the hub with a stiff sensor (50 times the §5 design).

sensor:
  design: null
  stiffness_diagonal: [9.75e7, 5.25e7, 5.25e7, 1.8215e6, 1.8145e6, 1.8145e6]  # 50 × §5 design
  range: [4.0e-5, 4.0e-5, 4.0e-5, 6.98e-4, 6.98e-4, 6.98e-4]  # 1/50 of ±2 mm, ±2°
  noise_std: [2.0e-8, 2.0e-8, 2.0e-8, 2.0e-7, 2.0e-7, 2.0e-7]  # 1/50: ~1 N, as before
  quantization: [1.0e-8, 1.0e-8, 1.0e-8, 1.0e-7, 1.0e-7, 1.0e-7]
  damping_diagonal: [7071.0, 5657.0, 5657.0, 212.0, 283.0, 283.0]  # √50 × §5: same ζ

plant:
  substeps: 4                        # 0.25 ms: the stiff tool modes reach 330 Hz
