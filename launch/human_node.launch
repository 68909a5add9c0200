<launch>
  <!-- The human node alone: /human_objects_srv (Objs). -->
  <arg name="seed" default="" doc="seed of the random orders; empty = a fresh one each run"/>
  <arg name="order" default="" doc="a fixed order such as '3,1,2'; empty = random"/>
  <node pkg="tiago_routine" type="human_node" name="human_node" output="screen" required="false">
    <param name="seed" value="$(arg seed)" type="str"/>
    <param name="order" value="$(arg order)" type="str"/>
  </node>
</launch>
