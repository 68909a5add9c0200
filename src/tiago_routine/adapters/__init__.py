"""ROS adapters: the classes that talk to topics, services, actions and tf for the nodes and the
operations' interfaces (the arm controller behind ObjectsManipulator's ArmInterface, the head
controller, the live laser and depth camera, Node B's and Node A's detectors), and the ROS
helpers they share (action clients' waits, tf lookups, action servers across clock jumps)."""
