# Stand-in for gazebo_msgs/ModelState (same fields): a model's pose and twist.
string model_name
geometry_msgs/Pose pose
geometry_msgs/Twist twist
# Frame the pose and twist are expressed in; empty or "world" = the world (map) frame.
string reference_frame
