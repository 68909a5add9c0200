"""Benchmark of the tag detector (with the depth correction, as the node runs it) and the
tag -> object-centre geometry on rendered views:
5 sides of the pick-up table x N seeds. Prints the detection rate per id (decoded / fully in
view), centre position error (mean, max), yaw error, and detector time per 640x480 frame.
No ROS: the camera pose is the simulator's, as tf would give it.

    python bench/bench_perception.py [--seeds 10] [--backend apriltag3|opencv] [--json FILE]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import cv2
import numpy as np
from results_file import write_results

from sim_bridge.scenario import load_scenario
from sim_bridge.sensors import CameraRenderer
from sim_bridge.snapshot import place_robot
from sim_bridge.world import build_world
from tiago_routine.operations.object_poses import TagObservation, object_from_tag
from tiago_routine.operations.tag_detection import BACKENDS, DEFAULT_BACKEND, TagDetector

SIDES = ((-0.27, 0.98, -90), (0.27, 0.98, -90), (0.0, -0.98, 90), (0.98, 0.0, 180), (-0.98, 0.0, 0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--backend", choices=BACKENDS, default=DEFAULT_BACKEND)
    parser.add_argument("--json")
    args = parser.parse_args()
    seen, decoded, errors, yaw_errors, times, views = {}, {}, [], [], [], 0
    for seed in [None, *range(1, args.seeds)]:
        world = build_world(load_scenario(seed=seed))
        data = world.make_data()
        camera = CameraRenderer(world.model)
        detector = TagDetector(
            {s.id: s.tag_size for s in world.catalog.specs}, backend=args.backend
        )
        table_x, table_y = world.scenario.pick_table
        for dx, dy, yaw in SIDES:
            place_robot(world, data, table_x + dx, table_y + dy, math.radians(yaw), (0.0, -0.65))
            gray = cv2.cvtColor(camera.rgb(data), cv2.COLOR_RGB2GRAY)
            depth = camera.depth(data)
            start = time.perf_counter()
            intrinsics = camera.intrinsics()
            detections, _ = detector.detect(gray, intrinsics)
            detections = [TagDetector.refine_with_depth(d, depth, intrinsics) for d in detections]
            times.append(time.perf_counter() - start)
            views += 1
            optical = data.body("xtion_rgb_optical_frame")
            rotation = optical.xmat.reshape(3, 3)
            visible = {
                i
                for i in world.object_bodies
                if world.tag_in_view(data, camera.intrinsics(), i, whole_plate=False, margin_px=5.0)
            }
            for tag_id in visible:
                seen[tag_id] = seen.get(tag_id, 0) + 1
            for detection in detections:
                observation = TagObservation(
                    detection.tag_id,
                    rotation @ detection.position + optical.xpos,
                    rotation @ detection.rotation,
                )
                pose = object_from_tag(observation, world.catalog)
                body = data.body(world.object_bodies[detection.tag_id])
                errors.append(float(np.linalg.norm(pose.position - body.xpos)))
                true_heading = body.xmat.reshape(3, 3)[:, 0]
                yaw_error = math.atan2(pose.rotation[1, 0], pose.rotation[0, 0]) - math.atan2(
                    true_heading[1], true_heading[0]
                )
                # Hexagons look the same every 60 degrees, the cube every 90: compare modulo.
                symmetry = {"hexagonal_prism": 60.0, "box": 90.0}.get(
                    world.catalog[detection.tag_id].shape, 360.0
                )
                degrees = math.degrees(yaw_error) % symmetry
                yaw_errors.append(min(degrees, symmetry - degrees))
                if detection.tag_id in visible:
                    decoded[detection.tag_id] = decoded.get(detection.tag_id, 0) + 1
        camera.close()
    figures = {
        "backend": args.backend,
        "views": views,
        "detection_rate_per_id": {
            i: round(decoded.get(i, 0) / n, 3) for i, n in sorted(seen.items())
        },
        "centre_error_mm_mean": 1000 * statistics.mean(errors),
        "centre_error_mm_max": 1000 * max(errors),
        "yaw_error_deg_mean": statistics.mean(yaw_errors),
        "yaw_error_deg_max": max(yaw_errors),
        "detector_ms_median": 1000 * statistics.median(times),
        "detections": len(errors),
    }
    for key, value in figures.items():
        print(f"{key:24s} {value:.3f}" if isinstance(value, float) else f"{key:24s} {value}")
    if args.json:
        write_results(args.json, figures)


if __name__ == "__main__":
    main()
