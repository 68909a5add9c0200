"""tiago_routine: the pick-and-delivery routine of TIAGo, a Python port of the original C++ one.

Sub-packages mirror the original: ``nodes`` (the ROS entry points: parameters and wiring),
``operations`` (what nodes do), ``models`` (containers of the task's entities) and ``util``
(geometry and helpers), plus ``adapters`` (the ROS side of the operations' interfaces: action
clients, tf, topics). Only ``nodes`` and ``adapters`` import rospy; the rest is plain Python
that takes numbers and returns numbers (test/test_layers.py holds it so).
"""
