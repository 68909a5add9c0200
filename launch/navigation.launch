<launch>
  <!-- Navigation: the map (walls only), localization (map -> odom), move_base and the
       original's NavigationActionServer with its ObstaclesDetector. -->
  <arg name="initial_pose" default="[0.0, 0.0, 0.0]" doc="x, y, yaw of the robot in the map"/>
  <node pkg="tiago_routine" type="map_server" name="map_server" output="screen"/>
  <node pkg="tiago_routine" type="localization" name="localization" output="screen"
        respawn="true">
    <rosparam param="initial_pose" subst_value="true">$(arg initial_pose)</rosparam>
  </node>
  <node pkg="tiago_routine" type="move_base" name="move_base" output="screen" respawn="true"/>
  <node pkg="tiago_routine" type="navigation_action_server" name="navigation_action_server"
        output="screen" respawn="true"/>
</launch>
