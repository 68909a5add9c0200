"""``~cases``: which of a rostest node's test cases run (space-separated name prefixes; empty:
all). The randomized-scene variants of a launch rerun only the cases the scene changes: the
default-scene launch already runs the others on the same code."""

import unittest

import rospy


def skip_unless_selected(test: unittest.TestCase) -> None:
    """For ``setUp``: skips ``test`` when ``~cases`` names others."""
    cases = str(rospy.get_param("~cases", "")).split()
    name = test._testMethodName
    if cases and not any(name.startswith(case) for case in cases):
        test.skipTest(f"not among ~cases {cases}: the scene does not change it")
