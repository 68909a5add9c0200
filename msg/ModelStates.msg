# Stand-in for gazebo_msgs/ModelStates (same fields): ground truth of every model.
string[] name
geometry_msgs/Pose[] pose
geometry_msgs/Twist[] twist
