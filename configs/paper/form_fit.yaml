# Paper §6, Fig. 11/12: the screws meet the threaded holes of the wheel hub and are held there
# by form fit. Lateral forces can now be exerted, within the backlash of the screwdrivers and
# of the screw mounts; the steering angle and the camber of the hub are still not measurable,
# so the rotation of the tool is free as in point-surface contact.
# Everything else is the point-surface experiment (Fig. 9/10).
extends: point_surface.yaml
name: form_fit
description: Screws in the threaded holes, held by form fit with backlash (paper Fig. 11/12).

contact:
  type: form_fit
  backlash: 0.5e-3                   # m: radial play of a screw in its hole and mount
  lateral_stiffness: 2.0e6           # N/m: screw shank against the thread, through the mount
  hole_depth: 0.02                   # m: the wall acts once the tip is within 20 mm of the face
