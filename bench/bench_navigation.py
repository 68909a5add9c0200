"""Benchmark of navigation through ROS: the bridge (real_time_factor 0, odometry drift as the
scenario says) and the navigation stack launched, a tour of goals sent to /navigation. Prints
the success rate, final position and yaw error (ground truth), time to goal over
(straight-line distance / max speed), the tour's sim time, localization error at each stop
(estimate vs ground truth, mean and max), contacts, and the global planner's time on the same
goals (in process).

    python bench/bench_navigation.py [--laps 2] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

from ros_launch import launched, report

# The default scene's stops; from one side of the pick-up table to the other through crossing
# poses east of it, as the original's navigation tree (and the navigation rostest) does.
TOUR = (
    (7.55, -2.0, -90.0),
    (8.93, -2.2, -90.0),
    (8.93, -3.76, -90.0),
    (7.72, -4.0, 90.0),
    (8.93, -3.76, 90.0),
    (8.93, -2.2, 90.0),
    (8.1, -2.0, -90.0),
    (10.587, -1.1, 90.0),
    (11.587, 0.45, -90.0),
    (12.587, -1.1, 90.0),
    (11.3, -2.5, 90.0),
)


def planning_times(goals) -> list[float]:
    from tiago_routine.models.occupancy_grid import load_map
    from tiago_routine.operations.costmap import Costmap
    from tiago_routine.operations.global_planner import plan

    costmap = Costmap(load_map())
    times, start = [], (0.0, 0.0)
    for x, y, _ in goals:
        began = time.perf_counter()
        plan(costmap, start, (x, y))
        times.append(time.perf_counter() - began)
        start = (x, y)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--laps", type=int, default=2)
    parser.add_argument("--json")
    args = parser.parse_args()
    goals = [g for _ in range(args.laps) for g in TOUR]
    from tiago_routine.util.navigation_config import load_navigation_config

    max_speed = float(load_navigation_config()["local_planner"]["max_linear"])
    runs = []
    with launched("tiago_routine", "navigation_sim.launch", "real_time_factor:=0", startup=4.0):
        import actionlib
        import rospy
        import tf2_ros
        from actionlib_msgs.msg import GoalStatus
        from std_msgs.msg import String

        from tiago_routine.adapters.ros_clients import wait_for_result
        from tiago_routine.adapters.tf_lookup import lookup
        from tiago_routine.msg import NavigationAction, NavigationGoal
        from tiago_routine.srv import GetContacts, GetModelState
        from tiago_routine.util.conversions import from_transform

        rospy.init_node("bench_navigation", anonymous=True, disable_signals=True)
        rospy.wait_for_message("/localization/status", String, timeout=60.0)
        truth = rospy.ServiceProxy("/sim/get_model_state", GetModelState)
        contacts = rospy.ServiceProxy("/sim/get_contacts", GetContacts)
        tf_buffer = tf2_ros.Buffer()
        tf2_ros.TransformListener(tf_buffer)
        client = actionlib.SimpleActionClient("/navigation", NavigationAction)
        client.wait_for_server(rospy.Duration(60.0))
        contacts(clear=True)

        def robot():
            pose = truth(model_name="tiago", relative_entity_name="world").pose
            q = pose.orientation
            return pose.position.x, pose.position.y, math.atan2(2 * q.w * q.z, 1 - 2 * q.z * q.z)

        for x, y, yaw in goals:
            before = robot()
            goal = NavigationGoal()
            goal.header.frame_id = "map"
            goal.target_pose.position.x, goal.target_pose.position.y = x, y
            goal.target_pose.orientation.z = math.sin(math.radians(yaw) / 2)
            goal.target_pose.orientation.w = math.cos(math.radians(yaw) / 2)
            sim_start, wall_start = rospy.get_time(), time.monotonic()
            client.send_goal(goal)
            wait_for_result(client, 600.0)
            sim_time, wall_time = rospy.get_time() - sim_start, time.monotonic() - wall_start
            after = robot()
            estimate = from_transform(
                lookup(tf_buffer, "map", "base_footprint", rospy.Time(0), 1.0)
            )
            log = contacts(clear=True)
            straight = math.hypot(x - before[0], y - before[1])
            runs.append(
                {
                    "goal": [x, y, yaw],
                    "succeeded": client.get_state() == GoalStatus.SUCCEEDED,
                    "status": client.get_goal_status_text(),
                    "error_m": math.hypot(after[0] - x, after[1] - y),
                    "yaw_error_deg": abs(
                        math.degrees(math.remainder(after[2] - math.radians(yaw), math.tau))
                    ),
                    "sim_s": sim_time,
                    "wall_s": wall_time,
                    "time_ratio": sim_time / max(straight / max_speed, 1e-6),
                    "localization_error_m": math.hypot(
                        estimate[0] - after[0], estimate[1] - after[1]
                    ),
                    "localization_yaw_error_deg": abs(
                        math.degrees(math.remainder(estimate[2] - after[2], math.tau))
                    ),
                    "contacts": len(log.robot_bodies),
                    "touched": sorted(
                        {
                            f"{a}-{b}"
                            for a, b in zip(log.robot_bodies, log.other_bodies, strict=True)
                        }
                    ),
                }
            )
            print(json.dumps(runs[-1]))
    planning = planning_times(goals)
    ok = [r for r in runs if r["succeeded"]]
    summary = {
        "goals": len(runs),
        "success_rate": len(ok) / len(runs),
        "error_mm_mean": 1000 * statistics.fmean(r["error_m"] for r in ok),
        "error_mm_max": 1000 * max(r["error_m"] for r in ok),
        "yaw_error_deg_mean": statistics.fmean(r["yaw_error_deg"] for r in ok),
        "yaw_error_deg_max": max(r["yaw_error_deg"] for r in ok),
        "time_ratio_median": statistics.median(r["time_ratio"] for r in ok),
        "sim_s_total": sum(r["sim_s"] for r in runs),  # the whole tour
        "wall_s_median": statistics.median(r["wall_s"] for r in ok),
        "localization_error_mm_mean": 1000
        * statistics.fmean(r["localization_error_m"] for r in runs),
        "localization_error_mm_max": 1000 * max(r["localization_error_m"] for r in runs),
        "localization_yaw_error_deg_max": max(r["localization_yaw_error_deg"] for r in runs),
        "goals_with_contacts": sum(r["contacts"] > 0 for r in runs),
        "global_planning_s_median": statistics.median(planning),
        "global_planning_s_max": max(planning),
    }
    report(summary, runs, args.json)


if __name__ == "__main__":
    main()
