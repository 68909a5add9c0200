<launch>
  <!-- Perception: the tag detector (apriltag_ros' role) and Node B (/detected_objects). -->
  <arg name="head_tilt" default="-0.65" doc="head_2 angle for the table (the original's)"/>
  <node pkg="tiago_routine" type="tag_detector" name="tag_detector" output="screen"
        respawn="true"/>
  <node pkg="tiago_routine" type="node_b_service_server" name="node_b_service_server"
        output="screen" respawn="true">
    <param name="head_tilt" value="$(arg head_tilt)"/>
  </node>
</launch>
