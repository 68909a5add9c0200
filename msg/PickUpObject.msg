# An object to pick up (tag ids 1..3), as the original's PickUpObject.msg.
int32 object_id
geometry_msgs/Pose object_position
