"""What the nodes do, as plain Python classes with no rospy in them where it can be helped."""
