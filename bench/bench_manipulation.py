"""Benchmark of pick and place (the ObjectsManipulator on the bare simulator, no ROS): for each
seed and each object, the robot is put at the pick pose, the objects are found by the tag
detector on the rendered camera images (head tilted and swept as Node B's), the object is
picked, the robot is put in front of the delivery table of its colour, and it is placed.
The detections are Node B's: the view ahead and a head sweep to each side.

Prints pick and place success rates, planning time per motion (median, p95), arm time per
pick and per place and the sim time each takes (sim s: the arm's motions, then the fingers'
and the settling too), contacts of the robot with obstacles, tables and other objects,
the place error, and wall time.

    python bench/bench_manipulation.py [--seeds 10] [--json FILE]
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
import yaml
from results_file import write_results

from sim_bridge.scenario import load_room, load_scenario
from sim_bridge.sensors import CameraRenderer
from sim_bridge.simulation import Simulation
from sim_bridge.snapshot import place_robot
from sim_bridge.tiago import robot_description_xml
from sim_bridge.world import build_world
from test_support.direct_arm import DirectArm, optical_in_base
from test_support.oracles import delivery_approach, pick_approach
from tiago_routine.adapters.objects_detector import DetectionSettings, detection_views
from tiago_routine.errors import TiagoRoutineError
from tiago_routine.operations.grasps import Pose
from tiago_routine.operations.manipulation_scene import Detection
from tiago_routine.operations.manipulation_settings import ManipulationConfig
from tiago_routine.operations.object_poses import TagObservation, object_from_tag
from tiago_routine.operations.objects_manipulator import ObjectsManipulator
from tiago_routine.operations.tag_detection import TagDetector
from tiago_routine.util.paths import config_file

HEAD = (0.0, -0.65)  # Node B's detection pose of the head
COLOUR = {1: "blue", 2: "green", 3: "red"}


def detect(world, sim, camera, detector) -> list[Detection]:
    """Tag detections as Node B makes them: its views (detection_views: ahead, the head
    swept to each side, then a row further up) until every id is seen; the first sighting of
    each id counts."""
    found: dict[int, Detection] = {}
    for pan, tilt in detection_views(DetectionSettings()):
        x, y, yaw = sim.base_pose()
        place_robot(world, sim.data, x, y, yaw, (pan, tilt))
        sim.step(300)
        for detection in detect_view(world, sim, camera, detector):
            found.setdefault(detection.id, detection)
        if set(world.catalog.ids) <= set(found):
            break
    x, y, yaw = sim.base_pose()
    place_robot(world, sim.data, x, y, yaw, HEAD)
    sim.step(300)
    return list(found.values())


def detect_view(world, sim, camera, detector) -> list[Detection]:
    """Tag detections of one rendered view, as objects in base_footprint (the camera pose is
    the simulator's, as tf would give it)."""
    gray = cv2.cvtColor(camera.rgb(sim.data), cv2.COLOR_RGB2GRAY)
    depth = camera.depth(sim.data)
    intrinsics = camera.intrinsics()
    found, _ = detector.detect(gray, intrinsics)
    rotation, origin = optical_in_base(sim.data)
    detections = []
    for tag in found:
        tag = TagDetector.refine_with_depth(tag, depth, intrinsics)
        pose = object_from_tag(
            TagObservation(tag.tag_id, rotation @ tag.position + origin, rotation @ tag.rotation),
            world.catalog,
        )
        detections.append(Detection(tag.tag_id, Pose(pose.position, pose.rotation)))
    return detections


def teleport(world, sim, x, y, yaw):
    """Move the robot (a held object comes along) and let everything settle."""
    sim.set_model_pose("tiago", [x, y, 0.0], [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
    place_robot(world, sim.data, x, y, yaw, HEAD)
    sim.step(500)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--only", type=int, nargs="*", help="these seeds (0: the default scene)")
    parser.add_argument("--json")
    parser.add_argument(
        "--blind", action="store_true", help="no depth frames for Node C (its scene without them)"
    )
    args = parser.parse_args()
    config = ManipulationConfig.from_config(
        yaml.safe_load(config_file("manipulation.yaml").read_text()),
        yaml.safe_load(config_file("room.yaml").read_text()),
    )
    room = load_room()
    xml = robot_description_xml()
    runs, planning, pick_times, place_times, place_errors = [], [], [], [], []
    pick_sim, place_sim = [], []  # sim s a pick or place takes (the fingers' moves too)
    began = time.monotonic()
    seeds = [None, *range(1, args.seeds)] if args.only is None else [s or None for s in args.only]
    for seed in seeds:
        world = build_world(load_scenario(seed=seed))
        sim = Simulation(world, seed=seed or 0)
        camera = CameraRenderer(world.model)
        detector = TagDetector({s.id: s.tag_size for s in world.catalog.specs})
        manipulator = ObjectsManipulator(
            xml,
            world.catalog,
            config,
            DirectArm(sim, None if args.blind else camera),
            seed=seed or 0,
        )
        for tag_id in (3, 1, 2):
            name = world.object_bodies[tag_id]
            run = {
                "seed": seed,
                "object": name,
                "detected": False,
                "picked": False,
                "placed": False,
            }
            runs.append(run)
            teleport(world, sim, *pick_approach(world.scenario, room, tag_id))
            detections = detect(world, sim, camera, detector)
            run["seen"] = sorted(d.id for d in detections)
            run["detected"] = tag_id in run["seen"]
            if not run["detected"]:
                continue
            sim.contacts.clear()
            rest = {b: sim.model_pose(b)[0] for b in world.object_bodies.values()}
            started = sim.data.time
            try:
                manipulator.pick(tag_id, detections)
            except TiagoRoutineError as error:
                run["depth_cells"] = manipulator.figures.depth_cells
                run["reason"] = f"pick: {error}"
                run["pick_contacts"] = sorted({f"{a}-{b}" for a, b in sim.contacts if b != name})
                manipulator.release_held()
                continue
            run["depth_cells"] = manipulator.figures.depth_cells
            planning += manipulator.figures.planning_times
            pick_times.append(manipulator.figures.arm_time)
            pick_sim.append(sim.data.time - started)
            moved = max(
                float(np.linalg.norm(sim.model_pose(b)[0] - p))
                for b, p in rest.items()
                if b != name
            )
            run["others_moved_mm"] = round(moved * 1000, 2)
            run["pick_contacts"] = sorted({f"{a}-{b}" for a, b in sim.contacts if b != name})
            run["picked"] = moved < 0.005 and not run["pick_contacts"]
            colour = COLOUR[tag_id]
            table = next(t for t in world.scenario.delivery_tables if t.colour == colour)
            centre = (table.x, table.y)
            teleport(world, sim, *delivery_approach(world.scenario, room, colour))
            sim.contacts.clear()
            started = sim.data.time
            try:
                manipulator.place()
            except TiagoRoutineError as error:
                run["reason"] = f"place: {error}"
                manipulator.release_held()
                continue
            planning += manipulator.figures.planning_times
            place_times.append(manipulator.figures.arm_time)
            place_sim.append(sim.data.time - started)
            sim.step(500)
            position, quaternion, _, _ = sim.model_pose(name)
            error = math.hypot(position[0] - centre[0], position[1] - centre[1])
            upright = abs(1 - 2 * (quaternion[1] ** 2 + quaternion[2] ** 2)) > math.cos(
                math.radians(5)
            )
            run["place_error_mm"] = round(error * 1000, 1)
            run["place_contacts"] = sorted({f"{a}-{b}" for a, b in sim.contacts if b != name})
            run["placed"] = bool(error < 0.05 and upright and not run["place_contacts"])
            place_errors.append(error)
        camera.close()
    detected = [r for r in runs if r["detected"]]
    figures = {
        "runs": len(runs),
        "target_detected": sum(r["detected"] for r in runs),
        "pick_success": round(sum(r["picked"] for r in detected) / max(1, len(detected)), 3),
        "place_success": round(sum(r["placed"] for r in detected) / max(1, len(detected)), 3),
        "planning_ms_median": round(1000 * statistics.median(planning), 1) if planning else None,
        "planning_ms_p95": round(1000 * float(np.percentile(planning, 95)), 1)
        if planning
        else None,
        "pick_arm_s_mean": round(statistics.mean(pick_times), 1) if pick_times else None,
        "place_arm_s_mean": round(statistics.mean(place_times), 1) if place_times else None,
        "pick_sim_s_mean": round(statistics.mean(pick_sim), 1) if pick_sim else None,
        "place_sim_s_mean": round(statistics.mean(place_sim), 1) if place_sim else None,
        "place_error_mm_mean": round(1000 * statistics.mean(place_errors), 1)
        if place_errors
        else None,
        "place_error_mm_max": round(1000 * max(place_errors), 1) if place_errors else None,
        # boxes from depth that no detection explained: a missed tag, or detection error
        "picks_with_depth_cells": sum(bool(r.get("depth_cells")) for r in runs),
        "contacts": sum(
            len(r.get("pick_contacts", [])) + len(r.get("place_contacts", [])) for r in runs
        ),
        "wall_s": round(time.monotonic() - began, 1),
    }
    for key, value in figures.items():
        print(f"{key:24s} {value}")
    for run in runs:
        if not (run["picked"] and run["placed"]):
            print("  failed:", run)
    if args.json:
        write_results(args.json, {"figures": figures, "runs": runs})


if __name__ == "__main__":
    main()
