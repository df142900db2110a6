# Where an entity is and how it moves (ground truth).

std_msgs/Header header             # the frame of all below (empty: the world) and the time
geometry_msgs/Pose pose            # in that frame
geometry_msgs/Twist twist          # velocities, observed in that frame
geometry_msgs/Accel acceleration   # accelerations, the same way
