<launch>
  <!-- The whole routine: the simulator bridge (and its tag detector), Node B, the human
       node, navigation (map server, localization, move_base, navigation server), Node C and
       Node A. The launch ends when Node A does (required); its exit code says whether every
       object was delivered. -->
  <arg name="extra_points_flag" default="true"
       doc="find the delivery tables with the laser and the camera (false: config's tables)"/>
  <arg name="scenario" default="default" doc="scenario file or name under config/scenarios"/>
  <arg name="seed" default="" doc="randomize the scenario with this seed; empty = as written"/>
  <arg name="human_seed" default="$(arg seed)" doc="seed of the human node's order"/>
  <arg name="order" default="" doc="a fixed order such as '3,1,2'; empty = the human's"/>
  <arg name="real_time_factor" default="0" doc="1.0 = real time, 0 = as fast as possible"/>
  <arg name="gui" default="false" doc="MuJoCo's viewer (needs a display)"/>
  <arg name="record" default="false" doc="rosbag of the key topics into ~/.ros"/>
  <arg name="report" default="" doc="Node A writes its own account of the run here (JSON)"/>
  <arg name="initial_pose" default="[0.0, 0.0, 0.0]" doc="x, y, yaw of the start in the map"/>
  <arg name="node_a_required" default="true" doc="the launch ends when Node A does"/>
  <arg name="enable_sim_control" default="false"
       doc="offer /sim/set_model_state and /sim/reset (tests and reports)"/>

  <include file="$(find tiago_routine)/launch/sim.launch">
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="camera_sync" value="true"/>
    <arg name="enable_sim_control" value="$(arg enable_sim_control)"/>
  </include>
  <include file="$(find tiago_routine)/launch/human_node.launch">
    <arg name="seed" value="$(arg human_seed)"/>
    <arg name="order" value="$(arg order)"/>
  </include>
  <include file="$(find tiago_routine)/launch/perception.launch"/>
  <include file="$(find tiago_routine)/launch/navigation.launch">
    <arg name="initial_pose" value="$(arg initial_pose)"/>
  </include>
  <include file="$(find tiago_routine)/launch/manipulation.launch"/>

  <node pkg="tiago_routine" type="node_a" name="node_a" output="screen"
        required="$(arg node_a_required)">
    <param name="extra_points_flag" value="$(arg extra_points_flag)"/>
    <param name="report" value="$(arg report)"/>
  </node>
  <node pkg="tiago_routine" type="routine_status" name="routine_status" output="screen"/>
  <include if="$(arg record)" file="$(find tiago_routine)/launch/record.launch"/>
</launch>
