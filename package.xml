<?xml version="1.0"?>
<package format="3">
  <name>tiago_routine</name>
  <version>0.1.0</version>
  <description>
    A TIAGo mobile manipulator picks three objects off a table, in the order a human node
    chooses, and delivers each to the table of its own colour: a Python (rospy) port of a
    C++ ROS 1 / Gazebo / MoveIt routine, running against a MuJoCo simulator bridge.
  </description>
  <maintainer email="maintainers@tiago-routine.org">tiago_routine maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>rospy</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>trajectory_msgs</depend>
  <depend>move_base_msgs</depend>
  <depend>actionlib</depend>
  <depend>actionlib_msgs</depend>
  <depend>tf2_ros</depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>std_srvs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>diagnostic_msgs</depend>

  <test_depend>rostest</test_depend>
</package>
