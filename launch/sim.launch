<launch>
  <!-- The MuJoCo simulator bridge: TIAGo's ROS 1 interface on the scenario's world. -->
  <arg name="scenario" default="default" doc="scenario file or name under config/scenarios"/>
  <arg name="seed" default="" doc="randomize the scenario with this seed; empty = as written"/>
  <arg name="real_time_factor" default="1.0" doc="1.0 = real time, 0 = as fast as possible"/>
  <arg name="camera" default="true" doc="render the head camera (RGB, depth, camera_info)"/>
  <arg name="camera_sync" default="false"
       doc="physics waits for each due camera frame (full camera rate in sim time, slower)"/>
  <arg name="base_sync" default="true"
       doc="physics waits for the next cmd_vel while the base drives (a loaded machine's late controller)"/>
  <arg name="base_sync_timeout" default="1.0" doc="wall s physics waits for that cmd_vel"/>
  <arg name="noise" default="true" doc="laser noise as the scenario says (false: none)"/>
  <arg name="gui" default="false" doc="MuJoCo's passive viewer (needs a display)"/>
  <arg name="enable_sim_control" default="false"
       doc="offer /sim/set_model_state and /sim/reset (tests and benchmarks)"/>

  <arg name="tag_detector" default="true"
       doc="/tag_detections from the camera (apriltag_ros' role, with the camera pipeline)"/>

  <arg name="respawn" default="false"
       doc="restart the bridge when it dies (fault tests); false: the launch ends with it"/>

  <param name="/use_sim_time" value="true"/>
  <!-- The robot description, the ROS way: the URDF written from the MJCF's kinematic table,
       and robot_state_publisher turning /joint_states into the links' tf (as on TIAGo). -->
  <param name="robot_description" command="$(find tiago_routine)/scripts/tiago_urdf"/>
  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher">
    <param name="publish_frequency" value="25.0"/>
  </node>
  <node pkg="tiago_routine" type="sim_bridge" name="sim_bridge" output="screen"
        required="$(eval not respawn)" respawn="$(arg respawn)">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="seed" value="$(arg seed)" type="str"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="camera" value="$(arg camera)"/>
    <param name="camera_sync" value="$(arg camera_sync)"/>
    <param name="base_sync" value="$(arg base_sync)"/>
    <param name="base_sync_timeout" value="$(arg base_sync_timeout)"/>
    <param name="noise" value="$(arg noise)"/>
    <param name="gui" value="$(arg gui)"/>
    <param name="enable_sim_control" value="$(arg enable_sim_control)"/>
  </node>
  <!-- Renders nothing until someone subscribes to /tag_detections. -->
  <node if="$(arg tag_detector)" pkg="tiago_routine" type="tag_detector" name="tag_detector"
        output="screen" respawn="true"/>
</launch>
