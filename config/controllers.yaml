# TIAGo's ros_control controllers as the bridge offers them (tiago_controller_configuration).
# Tolerances in rad or m; goal_time: default goal_time_tolerance, s.
controllers:
  arm_controller:
    joints: [arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint, arm_6_joint,
             arm_7_joint]
    goal_tolerance: 0.02
    goal_time: 1.0
  torso_controller:
    joints: [torso_lift_joint]
    goal_tolerance: 0.01
    goal_time: 1.0
  head_controller:
    joints: [head_1_joint, head_2_joint]
    goal_tolerance: 0.02
    goal_time: 1.0
  gripper_controller:
    joints: [gripper_right_finger_joint, gripper_left_finger_joint]
    goal_tolerance: 0.002
    goal_time: 1.0
    # Closing on an object the fingers stall short of the goal: a stall (speed below this,
    # m/s, for stall_time s after the trajectory's end) counts as success.
    stall_velocity: 0.002
    stall_time: 0.1

# The mobile base controller (robot.md §7).
mobile_base_controller:
  max_linear_velocity: 1.0
  max_reverse_velocity: 0.2
  max_angular_velocity: 2.09
  max_linear_acceleration: 1.0
  max_angular_acceleration: 2.09
  cmd_vel_timeout: 0.25
  odom_rate: 50.0
