# The object (car body) as the controller knows it from the vision / distance measurement
# (paper section 2). Published at the controller rate on /fcctl/object/tracking with tracking
# enabled. header.stamp is the simulation time of the interface instant, header.frame_id
# "world"; displacements are from the object's pose at t = 0, world frame.

std_msgs/Header header

# Newest measurement the controller has received [m].
geometry_msgs/Vector3 measured_displacement

# Its age: now minus the time it was taken [s].
float64 measurement_age

# The controller's estimate of the displacement now [m] (the measurement carried forward by
# the velocity estimate when the controller extrapolates) and of its velocity [m/s].
geometry_msgs/Vector3 estimated_displacement
geometry_msgs/Vector3 estimated_velocity
