"""The frame, topic and head joint names the robot's software and the simulator share,
defined once.

Frames follow REP-105 and TIAGo's URDF; topics are those of PAL's TIAGo (the Xtion's
``/xtion/...``, the base's ``/mobile_base_controller/...``) so that the nodes run unchanged
against PAL's simulation. The simulator's own ``/sim/...`` services are named in the bridge.
"""

MAP_FRAME = "map"
ODOM_FRAME = "odom"
BASE_FRAME = "base_footprint"
LASER_FRAME = "base_laser_link"
TORSO_FRAME = "torso_lift_link"
CAMERA_FRAME = "xtion_rgb_optical_frame"  # RGB and registered depth share it
HEAD_JOINTS = ("head_1_joint", "head_2_joint")  # pan, tilt

RGB_TOPIC = "/xtion/rgb/image_raw"
RGB_INFO_TOPIC = "/xtion/rgb/camera_info"
DEPTH_TOPIC = "/xtion/depth_registered/image_raw"
DEPTH_INFO_TOPIC = "/xtion/depth_registered/camera_info"
# The registered depth at a fraction of the resolution (the namespace image_proc's
# crop_decimate would publish): the costmap's depth layer needs no more.
DECIMATED_DEPTH_TOPIC = "/xtion/depth_registered/decimated/image_raw"
DECIMATED_DEPTH_INFO_TOPIC = "/xtion/depth_registered/decimated/camera_info"
SCAN_TOPIC = "/scan"
CMD_VEL_TOPIC = "/mobile_base_controller/cmd_vel"
ODOM_TOPIC = "/mobile_base_controller/odom"
