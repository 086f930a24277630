# State of the fcctl force controller in one interface cycle T0.
# Published at the controller rate on /fcctl/controller/state. header.stamp is the
# simulation time of the interface instant, header.frame_id is "tcp" (nominal tcp a).
# Wrenches are (force [N], torque [N m]); rotations are rotation vectors [rad].

# Values of phase (fcctl.ports.PHASE_*).
uint8 PHASE_TARE=0
uint8 PHASE_FREE=1
uint8 PHASE_APPROACH=2
uint8 PHASE_CONTACT=3

std_msgs/Header header

# Compensation stage of the run, named after the paper's sections: none, 4.2, 4.3, 4.4.
string stage

# Controller phase, one of the PHASE_* constants above.
uint8 phase

# Point-surface contact detected (section 4.1).
bool contact_detected

# Factor delta of section 4.1, in [0, 1], dimensionless.
float64 delta

# Expected rotational displacement phi0 at the tcp from the compliance model [rad], tcp frame.
float64[3] phi0

# Measured rotational displacement of the real tcp a' relative to the nominal tcp a [rad],
# tcp frame.
float64[3] measured_rotation_tcp

# Condition 1 of section 4.1 in [0, 1]: no torque at the tcp (judged against the measurement
# noise) and the measured rotational displacement near phi0.
float64 condition_torque

# Condition 2 of section 4.1 in [0, 1]: the Kalman estimate of the object (surface)
# orientation is uncertain or far from the tcp orientation. delta = condition_torque *
# condition_orientation.
float64 condition_orientation

# Kalman estimate of the object (surface) orientation relative to the reference pose
# [rad], reference frame, and its standard deviation (root of the largest variance) [rad].
float64[3] object_rotation
float64 object_rotation_std

# Wrench exerted by the robot, from the tared sensor reading [N, N m], tcp frame.
geometry_msgs/Wrench measured_wrench_tcp

# Desired wrench (ftd, mtd) after the ramp [N, N m], tcp frame.
geometry_msgs/Wrench desired_wrench_tcp

# Sensor reading beyond its range, per axis x, y, z, alpha, beta, gamma of the sensor frame.
bool[6] saturated
