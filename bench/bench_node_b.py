"""Benchmark of Node B through ROS: the bridge, the tag detector and Node B launched
(real_time_factor 0) per seed, the robot teleported to the three pick poses, /detected_objects
called at each. Prints the service latency (sim and wall s), detections per id, and the object
centre error against the simulator's ground truth.

    python bench/bench_node_b.py [--seeds 10] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

from ros_launch import launched, report

LAUNCH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "launch")

# x, y, yaw (deg) in the map: the pick poses of the default scene (facts/world.md §5); in the
# randomized scenes the objects move on the table, the table stays.
PICK_POSES = ((8.1, -2.0, -90.0), (7.55, -2.0, -90.0), (7.72, -4.0, 90.0))
NAMES = {1: "blue_hexagon", 2: "green_triangle", 3: "red_cube"}
NAMES.update({i: f"gold_obstacle_{i}" for i in (4, 5, 6, 7)})


def one_seed(seed: int | None, camera_sync: bool) -> dict:
    """Launch, call Node B at each pick pose; the figures of this seed."""
    seed_arg = [f"seed:={seed}"] if seed is not None else []
    with launched(
        f"{LAUNCH}/sim.launch",
        f"{LAUNCH}/perception.launch",
        "real_time_factor:=0",
        "enable_sim_control:=true",
        f"camera_sync:={str(camera_sync).lower()}",
        *seed_arg,
    ):
        import numpy as np
        import rospy
        from std_srvs.srv import Trigger

        from tiago_routine.msg import ModelState
        from tiago_routine.srv import DetectedObjects, GetModelState, SetModelState

        rospy.init_node("bench_node_b", anonymous=True, disable_signals=True)
        for service in ("/detected_objects", "/sim/set_model_state"):
            rospy.wait_for_service(service, timeout=60.0)
        detect = rospy.ServiceProxy("/detected_objects", DetectedObjects)
        truth = rospy.ServiceProxy("/sim/get_model_state", GetModelState)
        set_state = rospy.ServiceProxy("/sim/set_model_state", SetModelState)
        rospy.ServiceProxy("/sim/reset", Trigger)()
        views = []
        for x, y, yaw_deg in PICK_POSES:
            yaw = math.radians(yaw_deg)
            state = ModelState(model_name="tiago")
            state.pose.position.x, state.pose.position.y = x, y
            state.pose.orientation.w, state.pose.orientation.z = (
                math.cos(yaw / 2),
                math.sin(yaw / 2),
            )
            set_state(state)
            sim_start, wall_start = rospy.get_time(), time.monotonic()
            response = detect(is_ready=True)
            view = {
                "latency_sim_s": rospy.get_time() - sim_start,
                "latency_wall_s": time.monotonic() - wall_start,
                "message": response.message,
                "errors_mm": {},
            }
            c, s = math.cos(yaw), math.sin(yaw)
            bodies = [(o.object_id, o.object_position) for o in response.objects]
            bodies += [(o.obstacle_id, o.obstacle_position) for o in response.obstacles]
            for tag_id, pose in bodies:
                p = truth(model_name=NAMES[tag_id], relative_entity_name="world").pose.position
                dx, dy = p.x - x, p.y - y
                true_in_base = np.array([c * dx + s * dy, -s * dx + c * dy, p.z])
                seen = np.array([pose.position.x, pose.position.y, pose.position.z])
                view["errors_mm"][tag_id] = float(np.linalg.norm(seen - true_in_base) * 1000)
            views.append(view)
        rospy.signal_shutdown("done")
        return {"seed": seed, "views": views}


def summarize(runs: list[dict]) -> dict:
    views = [v for run in runs for v in run["views"]]
    errors = [e for v in views for e in v["errors_mm"].values()]
    per_id = {i: sum(str(i) in v["errors_mm"] for v in views) for i in NAMES}
    return {
        "views": len(views),
        "detections_per_id": per_id,
        "centre_error_mm_mean": statistics.fmean(errors) if errors else math.nan,
        "centre_error_mm_max": max(errors, default=math.nan),
        "latency_sim_s_median": statistics.median(v["latency_sim_s"] for v in views),
        "latency_sim_s_max": max(v["latency_sim_s"] for v in views),
        "latency_wall_s_median": statistics.median(v["latency_wall_s"] for v in views),
        "latency_wall_s_max": max(v["latency_wall_s"] for v in views),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--seed", help=argparse.SUPPRESS)  # one seed, in a child process
    parser.add_argument("--camera-sync", action="store_true", help="the bridge's ~camera_sync")
    parser.add_argument("--json")
    args = parser.parse_args()
    if args.seed is not None:
        run = one_seed(None if args.seed == "none" else int(args.seed), args.camera_sync)
        with open(args.json, "w") as handle:
            json.dump(run, handle)
        return
    runs = []
    # rospy joins one master per process: each seed's launch is measured in a child.
    for seed in ["none", *map(str, range(1, args.seeds))]:
        with tempfile.NamedTemporaryFile(suffix=".json") as out:
            subprocess.run(
                [sys.executable, __file__, "--seed", seed, "--json", out.name]
                + (["--camera-sync"] if args.camera_sync else []),
                check=True,
            )
            runs.append(json.load(out))
    summary = summarize(runs)
    report(summary, runs, args.json)


if __name__ == "__main__":
    main()
