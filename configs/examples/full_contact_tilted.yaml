# Full contact on an object tilted by 10 mrad: the tool's face first meets the object's at one
# edge and rides on it, carrying the largest torque a face of radius r can, f_n × r, while the
# controller turns the tool until the faces lie flat (`alignment_time_s` in the summary, about
# 8 s); the force meanwhile is short of f_d by what the edge's statics predict
# (tests/experiment/test_mechanisms.py), and `force_error_rms_contact_N` shows it. Everything
# else is configs/examples/full_contact.yaml.
extends: full_contact.yaml
name: full_contact_tilted
description: Flat face on a face tilted by 10 mrad; the face rides on its edge until aligned.

contact:
  object:
    offset: {position: [0.0, 0.0, 0.0], rotvec: [0.0, 0.010, 0.0]}  # tilted by 10 mrad
