<launch>
  <!-- Manipulation: Node C (/object_manipulation) on the robot description the bridge put on
       the parameter server, the arm, torso and gripper controllers and the link attacher. -->
  <arg name="seed" default="0" doc="seed of the IK's random restarts"/>
  <node pkg="tiago_routine" type="node_c_action_server" name="node_c_action_server"
        output="screen" respawn="true">
    <param name="seed" value="$(arg seed)"/>
  </node>
</launch>
