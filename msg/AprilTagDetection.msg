# Stand-in for apriltag_ros/AprilTagDetection (same fields).
# Tag ID(s): one entry for a standalone tag.
int32[] id
# Tag size(s): edge of the black square, metres, in the same order as the ids.
float64[] size
# Pose of the tag in the camera's optical frame (REP-103 tag frame as apriltag_ros:
# z out of the tag's face, x to the tag's right, y down as printed).
geometry_msgs/PoseWithCovarianceStamped pose
