# Named configurations of TIAGo (facts/robot.md §3), as the original MoveIt setup's. rad, m.
joints: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint,
         arm_6_joint, arm_7_joint]
poses:
  home: [0.15, 0.20, -1.34, -0.20, 1.94, -1.57, 1.37, 0.0]  # tucked, for driving
  unfold_arm: [0.30, 0.21, -0.2, -2.2, 1.15, -1.57, 0.2, 0.0]
  prepare_grasp: [0.34, 0.10, 0.47, -0.20, 1.56, 1.60, 0.25, 1.19]
head:
  default: {head_1_joint: 0.0, head_2_joint: 0.0}
gripper:  # each finger
  open: 0.044
  half: 0.024
  closed: 0.0
# The robot's configuration when a scene starts (arm tucked, gripper open, head level).
start:
  pose: home
  head: default
  gripper: open
