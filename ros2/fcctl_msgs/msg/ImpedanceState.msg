# Impedance-based adaptation of the desired pose and force (paper section 2.2), one interface
# cycle. Published at the controller rate on /fcctl/impedance/state with the adaptation on.
# header.stamp is the simulation time of the interface instant, header.frame_id "reference"
# (the programmed tcp pose). Modifications are (x, y, z [m], alpha, beta, gamma [rad]).

std_msgs/Header header

# rx_e: the modification explicit force control would command (eq. (1)).
float64[6] explicit_modification

# rx_d: the modification after the least-squares adaptation, commanded (eq. (1)-(3)).
float64[6] modification

# Desired wrench before the adaptation (ramp included) [N, N m], tcp frame; the adapted
# desired wrench is ControllerState.desired_wrench_tcp.
geometry_msgs/Wrench nominal_wrench_tcp
