"""tiago_routine: the pick-and-delivery routine of TIAGo, a Python port of the original C++ one.

Sub-packages mirror the original: ``nodes`` (ROS communication), ``operations`` (what nodes
do), ``models`` (containers of the task's entities) and ``util`` (geometry and helpers).
Only ``nodes`` imports rospy; the rest is plain Python that takes numbers and returns numbers.
"""
