"""Render a scene to PNG: a top view of the whole room or the robot's head-camera view.

    python -m sim_bridge.snapshot --scenario default --view top --out top.png
    python -m sim_bridge.snapshot --seed 3 --view xtion --out xtion.png \\
        --robot 7.55 -2.0 -90 --head -0 -0.65

For looking at a world while building it; nothing here is used by the routine.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")

import cv2
import mujoco
import numpy as np

from sim_bridge.scenario import load_scenario
from sim_bridge.sensors import CameraRenderer
from sim_bridge.world import World, build_world

TOP_VIEW_SIZE = (1600, 860)  # width, height
ROOM_CENTRE = (6.6, -1.35)  # map frame, m
ROOM_EXTENT = 8.6  # the top view shows this many metres vertically


def place_robot(
    world: World,
    data: mujoco.MjData,
    x: float,
    y: float,
    yaw: float,
    head: tuple[float, float] | None = None,
) -> None:
    """Teleport the robot (and point its head) in ``data``; servos hold the new pose."""
    model = world.model
    for name, value in zip(
        ("base_x_joint", "base_y_joint", "base_yaw_joint"), (x, y, yaw), strict=True
    ):
        data.qpos[model.joint(name).qposadr[0]] = value
    if head is not None:
        for name, value in zip(("head_1_joint", "head_2_joint"), head, strict=True):
            data.qpos[model.joint(name).qposadr[0]] = value
            data.ctrl[model.actuator(f"{name}_position").id] = value
    mujoco.mj_forward(model, data)


def render_top(world: World, data: mujoco.MjData) -> np.ndarray:
    """Orthographic top view of the room (north up)."""
    width, height = TOP_VIEW_SIZE
    renderer = mujoco.Renderer(world.model, height, width)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = [*ROOM_CENTRE, 0.0]
    camera.distance = 30.0
    camera.azimuth = 90.0
    camera.elevation = -90.0
    camera.orthographic = 1
    options = mujoco.MjvOption()
    world.model.vis.global_.fovy = ROOM_EXTENT  # orthographic: the visible height in metres
    renderer.update_scene(data, camera, options)
    image = renderer.render().copy()
    renderer.close()
    return image


def render_xtion(world: World, data: mujoco.MjData) -> np.ndarray:
    camera = CameraRenderer(world.model)
    image = camera.rgb(data)
    camera.close()
    return image


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--scenario", default=None, help="scenario file or name (default)")
    source.add_argument("--seed", type=int, default=None, help="randomized scene from this seed")
    parser.add_argument("--view", choices=("top", "xtion"), default="top")
    parser.add_argument("--out", required=True, help="PNG file to write")
    parser.add_argument(
        "--robot",
        type=float,
        nargs=3,
        metavar=("X", "Y", "YAW_DEG"),
        help="teleport the robot first",
    )
    parser.add_argument(
        "--head",
        type=float,
        nargs=2,
        metavar=("PAN", "TILT"),
        help="head joint angles in rad (default 0 0)",
    )
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario, seed=args.seed)
    world = build_world(scenario)
    data = world.make_data()
    if args.robot or args.head:
        x, y, yaw = args.robot or (
            scenario.robot.x,
            scenario.robot.y,
            math.degrees(scenario.robot.yaw),
        )
        place_robot(world, data, x, y, math.radians(yaw), tuple(args.head or (0.0, 0.0)))
    image = render_top(world, data) if args.view == "top" else render_xtion(world, data)
    if not cv2.imwrite(args.out, cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
        print(f"could not write {args.out}", file=sys.stderr)
        return 1
    print(f"{args.out}: {args.view} view of {scenario.name} ({image.shape[1]}x{image.shape[0]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
