# One packet of the robot's real-time interface (KUKA RSI, ABB EGM) and fcctl drive's answer to
# it. Published on /fcctl/drive/robot for every packet answered, in runs of fcctl drive only.
# header.stamp is the packet's arrival on the drive's clock (0 at the robot's first packet),
# header.frame_id "base".

# Values of command_state: the supervisor passes the sampled target; it ramps to a hold after
# a violated limit; it holds.
uint8 COMMAND_FOLLOWING=0
uint8 COMMAND_STOPPING=1
uint8 COMMAND_STOPPED=2

std_msgs/Header header

# From the packet's arrival to the answer's send [s].
float64 answer_latency

# The time the answer's target was sampled at: when the robot executes it [s].
float64 execution_time

# What the supervisor did, one of the COMMAND_* constants above.
uint8 command_state

# The joint positions the answer commands [rad] (an axis correction's absolute target, or the
# joints whose forward kinematics a Cartesian answer carries), in the order of /joint_states.
float64[] commanded_position
