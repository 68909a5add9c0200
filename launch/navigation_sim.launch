<launch>
  <!-- The simulator and the navigation stack alone (for trying navigation and its bench). -->
  <arg name="scenario" default="default"/>
  <arg name="seed" default=""/>
  <arg name="real_time_factor" default="1.0"/>
  <include file="$(find tiago_routine)/launch/sim.launch">
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="enable_sim_control" value="true"/>
  </include>
  <include file="$(find tiago_routine)/launch/navigation.launch"/>
</launch>
