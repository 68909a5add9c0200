"""Benchmark of the MuJoCo world alone (no ROS): compile time, physics real-time factor,
camera render times, laser ray-cast time. Prints the figures; run with the venv:

    python bench/bench_world.py [--seconds 20]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
from results_file import write_results

from sim_bridge.scenario import load_scenario
from sim_bridge.sensors import CameraRenderer, LaserScanner
from sim_bridge.world import build_world


def timed(function, repeats: int) -> list[float]:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="sim seconds of physics")
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args()
    scenario = load_scenario()
    compile_times = timed(lambda: build_world(scenario), 5)
    world = build_world(scenario)
    model, data = world.model, world.make_data()
    # Physics: the robot driving (base servo targets) so contacts and servos are all active.
    steps = int(args.seconds / model.opt.timestep)
    data.ctrl[model.actuator("base_x_joint_velocity").id] = 0.3
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    physics_wall = time.perf_counter() - start
    scanner = LaserScanner(model)
    scan_times = timed(lambda: scanner.scan(data, 0.01), 200)
    camera = CameraRenderer(model)
    renderer = mujoco.Renderer(model, 480, 640)
    rgb_times = timed(lambda: camera.rgb(data), 30)
    depth_times = timed(lambda: camera.depth(data), 30)
    figures = {
        "compile_s_median": statistics.median(compile_times),
        "physics_rtf": args.seconds / physics_wall,
        "physics_step_us": physics_wall / steps * 1e6,
        "laser_scan_ms_median": statistics.median(scan_times) * 1e3,
        "rgb_640x480_ms_median": statistics.median(rgb_times) * 1e3,
        "depth_640x480_ms_median": statistics.median(depth_times) * 1e3,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "gl_vendor_renderer": os.environ.get("MUJOCO_GL", ""),
    }
    renderer.close()
    camera.close()
    for key, value in figures.items():
        print(f"{key:28s} {value:.3f}" if isinstance(value, float) else f"{key:28s} {value}")
    if args.json:
        write_results(args.json, figures)


if __name__ == "__main__":
    main()
