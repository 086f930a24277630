# One controller cycle of fcctl drive on its own clock (the interface period T0). Published on
# /fcctl/drive/controller, in runs of fcctl drive only. header.stamp is the cycle's due time
# on the drive's clock (0 at the robot's first packet), header.frame_id "world".

std_msgs/Header header

# The cycle's computation: the robot's state and the sensor's reading read, the controller's
# cycle, the segment's knots in joints handed to the answering process [s].
float64 duration

# How late the cycle began after its due time [s].
float64 lateness
