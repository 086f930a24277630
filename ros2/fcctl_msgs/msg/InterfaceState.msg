# The robot interface in one interface cycle T0 (paper section 2): what happened to the
# segment the controller sent, and what the robot executes. Published at the controller rate
# on /fcctl/interface/state when packets can be lost or late, or with the direct controller.
# header.stamp is the simulation time of the interface instant, header.frame_id "world".

# Values of packet.
uint8 PACKET_ON_TIME=0
uint8 PACKET_LOST=1
uint8 PACKET_LATE=2

std_msgs/Header header

# Fate of the segment sent in this cycle, one of the PACKET_* constants above.
uint8 packet

# Age of the segment the robot executes after this cycle's tick: now minus the time it was
# computed [s]; -1 before the first segment has arrived.
float64 segment_age

# The robot ran past the last knot of its segment in this tick and holds that knot.
bool starved
