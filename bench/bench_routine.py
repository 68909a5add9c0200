"""The whole routine over seeds: success (all three delivered upright on the table of their
colour, ground truth), routine time in sim and wall seconds, achieved real-time factor, the
peak memory of the whole stack (the sum of every process's resident set, sampled each second),
the furthest an obstacle was pushed, the runs where the robot touched something, and the CPU
seconds of each process (bench/cpu_by_process.py).

Each run is ``make run``'s: pickup_delivery_routine.launch plus sim_bridge.routine_report, on
its own master and port, so ``--jobs N`` runs N scenes at once (each run's CPU and memory are
its own process trees'; its wall time is then shared with the others).

    python bench/bench_routine.py --seeds 10 [--jobs N]   (0 = the default scene)"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from cpu_by_process import CpuSampler, process_tree
from ros_launch import free_port, report

from sim_bridge.scenario import load_scenario

RUN_TIMEOUT = 1800.0  # wall s per routine
PAGE = os.sysconf("SC_PAGE_SIZE")


def resident_bytes(pids: list[int]) -> int:
    """Resident bytes of the processes ``pids`` (from /proc)."""
    total = 0
    for pid in pids:
        try:
            total += int(Path(f"/proc/{pid}/statm").read_text().split()[1]) * PAGE
        except (OSError, IndexError, ValueError):
            continue
    return total


def run_one(seed: int | None, extra: bool) -> dict:
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://localhost:{port}")
    out = Path(tempfile.mkdtemp(prefix="bench_routine."))
    env["ROS_HOME"] = str(out)
    start = "[0.0, 0.0, 0.0]"
    if seed is not None:
        robot = load_scenario(seed=seed).robot
        start = str([robot.x, robot.y, robot.yaw])
    began = time.monotonic()
    roots: list[int] = []
    tree: list[int] = []  # the run's processes: roots and their descendants, at each sample
    cpu = CpuSampler(lambda: tree)
    launch = subprocess.Popen(
        ["roslaunch", "-p", str(port), "tiago_routine", "pickup_delivery_routine.launch",
         f"seed:={'' if seed is None else seed}", f"extra_points_flag:={str(extra).lower()}",
         f"report:={out / 'node_a.json'}", f"initial_pose:={start}", "node_a_required:=false"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    roots.append(launch.pid)
    for _ in range(300):  # the report's private params need the master up
        probe = subprocess.run(["rosparam", "get", "/run_id"], env=env, capture_output=True)
        if probe.returncode == 0:
            break
        time.sleep(0.2)
    reporter = subprocess.Popen(
        [sys.executable, "-m", "sim_bridge.routine_report", f"_seed:={seed or ''}",
         f"_output:={out}", f"_node_a_report:={out / 'node_a.json'}", f"_timeout:={RUN_TIMEOUT}"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    roots.append(reporter.pid)
    peak = 0
    while reporter.poll() is None:
        tree = process_tree(roots)  # one walk of /proc for the memory and the CPU
        peak = max(peak, resident_bytes(tree))
        cpu.sample()
        time.sleep(1.0)
    wall = time.monotonic() - began
    launch.terminate()
    launch.wait(timeout=60)
    data = json.loads((out / "report.json").read_text()) if (out / "report.json").exists() else {}
    sim = data.get("routine_sim_s") or 0.0
    return {
        "seed": seed,
        "extra": extra,
        "success": bool(data.get("success")),
        "sim_s": sim,
        "wall_s": round(wall, 1),
        "rtf": round(sim / wall, 3) if wall else 0.0,
        "peak_memory_gb": round(peak / 1e9, 3),
        "objects": [(o["name"], o["correct"], o["reason"]) for o in data.get("objects", [])],
        "obstacle_pushed_max_mm": max(data.get("obstacles_moved_mm", {}).values(), default=0.0),
        "robot_contacts": [f"{c['robot']}-{c['other']}" for c in data.get("robot_contacts", [])],
        "cpu_s_by_process": cpu.by_name(),
        "output": str(out),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--only", type=int, nargs="*", help="these seeds (0: the default scene)")
    parser.add_argument("--no-extra", action="store_true", help="extra_points_flag false")
    parser.add_argument("--jobs", type=int, default=1, help="scenes run at once")
    parser.add_argument("--json")
    args = parser.parse_args()
    seeds = [None, *range(1, args.seeds)] if args.only is None else [s or None for s in args.only]

    def run(seed: int | None) -> dict:
        result = run_one(seed, not args.no_extra)
        print(json.dumps(result), flush=True)
        return result

    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        runs = list(pool.map(run, seeds))  # in the seeds' order
    good = [r for r in runs if r["success"]]
    summary = {
        "runs": len(runs),
        "jobs": args.jobs,
        "success_rate": len(good) / len(runs),
        "routine_sim_s_median": statistics.median(r["sim_s"] for r in good) if good else 0.0,
        "routine_sim_s_max": max((r["sim_s"] for r in good), default=0.0),
        "wall_s_median": statistics.median(r["wall_s"] for r in runs),
        "rtf_median": statistics.median(r["rtf"] for r in runs),
        "peak_memory_gb_max": max(r["peak_memory_gb"] for r in runs),
        "obstacle_pushed_max_mm": max(r["obstacle_pushed_max_mm"] for r in runs),
        "runs_with_robot_contacts": sum(bool(r["robot_contacts"]) for r in runs),
    }
    report(summary, runs, args.json)


if __name__ == "__main__":
    main()
