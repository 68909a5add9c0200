"""ROS communication: each module wires one node's topics, services and actions to operations."""
