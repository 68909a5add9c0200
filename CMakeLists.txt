cmake_minimum_required(VERSION 3.16)
project(tiago_routine)

# Only what message generation needs; the other run-time dependencies (package.xml) are Python
# modules, and some (move_base_msgs) ship no CMake config on Debian.
find_package(catkin REQUIRED COMPONENTS
  message_generation rospy std_msgs geometry_msgs trajectory_msgs actionlib_msgs
)

catkin_python_setup()

# The original's interfaces.
add_message_files(FILES
  PickUpObject.msg
  PickUpObstacle.msg
  # Stand-ins for packages Debian does not ship (apriltag_ros, control_msgs).
  AprilTagDetection.msg
  AprilTagDetectionArray.msg
  JointTolerance.msg
  # Stand-ins for gazebo_msgs (the simulator's ground truth).
  ModelState.msg
  ModelStates.msg
)
add_service_files(FILES
  DetectedObjects.srv
  # Stand-ins: the human node, gazebo_ros_link_attacher, gazebo_msgs.
  Objs.srv
  Attach.srv
  GetModelState.srv
  SetModelState.srv
  # Ground truth of the robot's contacts, for tests.
  GetContacts.srv
  # Sim control for tests (no gazebo counterpart with an argument).
  StepSimulation.srv
)
add_action_files(FILES
  Navigation.action
  ObjectManipulation.action
  # Stand-in for control_msgs/FollowJointTrajectory.
  FollowJointTrajectory.action
)
generate_messages(DEPENDENCIES
  std_msgs geometry_msgs trajectory_msgs actionlib_msgs
)

catkin_package(CATKIN_DEPENDS
  message_runtime rospy std_msgs geometry_msgs trajectory_msgs actionlib_msgs
)

file(GLOB NODE_SCRIPTS ${PROJECT_SOURCE_DIR}/scripts/*)
catkin_install_python(PROGRAMS ${NODE_SCRIPTS}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION}
)
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  file(GLOB ROSTESTS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/test/*.test)
  foreach(rostest_file ${ROSTESTS})
    add_rostest(${rostest_file})
  endforeach()
endif()
