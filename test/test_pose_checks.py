"""The pose checks every server applies to a client's pose (no ROS)."""

import math

import pytest

from tiago_routine.util.pose_checks import navigation_goal_problem, pose_problem

YAW_90 = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))


@pytest.mark.parametrize(
    ("position", "quaternion", "kwargs", "problem"),
    [
        ((1.0, 2.0, 0.0), YAW_90, {"planar": True}, ""),
        ((math.nan, 0.0, 0.0), YAW_90, {}, "non-finite"),
        ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), {}, "not a unit quaternion (norm 0.000)"),
        ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.5), {}, "norm 0.500"),
        ((0.0, 0.0, 0.0), (math.sin(0.1), 0.0, 0.0, math.cos(0.1)), {"planar": True}, "11.5 deg"),
        ((0.0, 0.0, 0.0), (math.sin(0.1), 0.0, 0.0, math.cos(0.1)), {}, ""),  # 3-D: fine
        ((1e308, 0.0, 0.0), YAW_90, {"max_distance": 5.0}, "1e+308 m from the origin"),
        ((3.0, 4.0, 0.0), YAW_90, {"max_distance": 5.0}, ""),
        ((6.8, -3.3, 1e308), YAW_90, {"planar": True}, "z 1e+308 m: a base goal lies on"),
        ((6.8, -3.3, 0.3), YAW_90, {"planar": True}, ""),
        ((6.8, -3.3, 1e308), YAW_90, {}, ""),  # 3-D and no bound: fine
    ],
)
def test_pose_problem(position, quaternion, kwargs, problem):
    found = pose_problem(position, quaternion, **kwargs)
    assert (found == "") if not problem else (problem in found), found


def test_navigation_goals_are_in_the_map_and_planar():
    assert navigation_goal_problem("map", (1.0, 0.0, 0.0), YAW_90) == ""
    assert navigation_goal_problem("", (1.0, 0.0, 0.0), YAW_90) == ""
    assert "goal frame 'odom'" in navigation_goal_problem("odom", (1.0, 0.0, 0.0), YAW_90)
    tilted = (0.0, math.sin(0.2), 0.0, math.cos(0.2))
    assert "deg off vertical" in navigation_goal_problem("map", (1.0, 0.0, 0.0), tilted)
