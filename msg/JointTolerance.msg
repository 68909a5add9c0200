# Stand-in for control_msgs/JointTolerance (same fields).
# Tolerances on position, velocity and acceleration around the setpoints.
# Two special values: 0 = unspecified (the controller's default applies),
# -1 = erased (no limit for this joint).
string name
float64 position      # rad or m
float64 velocity      # rad/s or m/s
float64 acceleration  # rad/s^2 or m/s^2
