# Full (6-DOF) contact: a flat face of the tool pressed onto a flat face of the object, as when
# the wheel sits on the hub in the goal pose. All six components are sensed, so the desired
# pose follows the object in every DOF, its orientation included: here the object is tilted by
# 10 mrad about the tcp y axis (the tilt β of the paper's figures).
extends: ../paper/point_surface.yaml
name: full_contact
description: Flat face on a flat, tilted object; all 6 DOF controlled.

contact:
  type: full
  tilt_stiffness: 5.0e5              # N m/rad: steel faces pressed together
  tilt_damping: 200.0                # N m s/rad
  face_radius: 0.15                  # m: a wheel-hub-sized face carries f_n × 0.15 m of torque
  object:
    offset: {position: [0.0, 0.0, 0.0], rotvec: [0.0, 0.010, 0.0]}  # tilted by 10 mrad

controller:
  # The face can carry a torque, so the lever-arm coupling must be in the desired offset:
  # with the full 6×6 tcp compliance the sensor's tilt under the push is predicted, the face
  # carries no torque, and force and torque are both those desired.
  compliance_model: tcp_coupled
  # The face can turn the tool only by its torque, at most f_n × face_radius ≈ 15 N m: that
  # deflects the sensor by 0.4 mrad, so each filter time constant aligns about that much. A
  # faster outer loop than the paper's 0.15 s aligns 10 mrad within the run (0.04-0.06 s do,
  # 0.08 s does not yet); 0.03 s is unstable with the 10 ms interface and its one cycle of
  # latency, so 0.06 s keeps a margin.
  filter_time_constant: 0.06
