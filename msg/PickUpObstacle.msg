# An obstacle on the pick-up table (tag ids 4..7), as the original's PickUpObstacle.msg.
int32 obstacle_id
geometry_msgs/Pose obstacle_position
