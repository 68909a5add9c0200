# Stand-in for apriltag_ros/AprilTagDetectionArray (same fields).
std_msgs/Header header
AprilTagDetection[] detections
