<launch>
  <!-- Perception: Node B (/detected_objects), on the tag detector that sim.launch starts
       (apriltag_ros' role; as the camera pipeline, it comes with the simulator). -->
  <arg name="head_tilt" default="-0.65" doc="head_2 angle for the table (the original's)"/>
  <node pkg="tiago_routine" type="node_b_service_server" name="node_b_service_server"
        output="screen" respawn="true">
    <param name="head_tilt" value="$(arg head_tilt)"/>
  </node>
</launch>
