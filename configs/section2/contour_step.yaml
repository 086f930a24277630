# §2.2 contour following: the tool presses with 100 N on a rigid part (a fixture, no car body
# suspension) and is moved along it, 60 mm along tcp y in 3 s; 30 mm on, the surface rises by
# 0.5 mm over a 5 mm edge (a weld seam, a panel joint). The programmed path does not know the
# step: explicit force control follows it (the force held, the path given up); the impedance
# adaptation of §2.2 trades the two (configs/comparisons/impedance_step.yaml).
# With the compliant sensor (230 N/mm at the tcp) the 0.5 mm step is 115 N if not followed.
extends: pressing.yaml
name: section2_contour_step
description: Contour following over a 0.5 mm step in the surface (§2.2).

contact:
  object:
    stiffness: null                  # rigid part on a fixture
  surface_step:
    height: 5.0e-4                   # m: the surface rises toward the tool by 0.5 mm
    position: 0.030                  # m along object y from the contact point: 30 mm on
    width: 0.005                     # m: a 5 mm edge (largest slope 0.15)
    axis: y

task:
  duration: 6.0                      # s: contact 0.66 s, hold from 2.16 s, move 2.2-5.2 s
  moves:                             # the programmed contour: along the surface, tcp y
    - {start: 2.2, duration: 3.0, displacement: [0.0, 0.06, 0.0, 0.0, 0.0, 0.0]}

controller:
  impedance:
    enabled: false                   # explicit force control; the comparison turns it on
    stiffness: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]   # K = I: the static force unbiased
    damping: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]     # D [s]
    inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]     # M [s²]
    horizon_cycles: 50               # n_imp: 0.5 s ahead, longer than D/K and √(M/K) here
