<launch>
  <!-- rosbag of the topics that replay a run: rosbag play with its clock option, and
       /use_sim_time set, gives /tf, /scan, odometry and Node A's status again
       (rostopic echo /node_a/status). -->
  <arg name="prefix" default="routine"
       doc="the bag is PREFIX_DATE.bag, relative to ~/.ros (ROS_HOME) unless absolute"/>
  <node pkg="rosbag" type="record" name="record"
        args="-o $(arg prefix) /clock /node_a/status /tf /tf_static /scan
              /mobile_base_controller/odom /joint_states /move_base/result /navigation/feedback
              /object_manipulation/feedback /sim/base_pose_ground_truth"/>
</launch>
