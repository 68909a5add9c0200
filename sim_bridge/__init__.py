"""sim_bridge: the MuJoCo side of tiago_routine — world and robot model, physics, ROS interface.

Only this package and the tests' ground truth may know where things really are; the routine
(``tiago_routine``) finds them with its sensors and never imports this package.
"""
