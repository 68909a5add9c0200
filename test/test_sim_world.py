"""The MuJoCo world and TIAGo model against the facts (robot.md, world.md), on real physics.

No ROS: these tests build the world, step MuJoCo, render with EGL and ray-cast the laser.
"""

from __future__ import annotations

import math
import os
import signal
import time

import cv2
import mujoco
import numpy as np
import pytest
from sim_helpers import (
    ARM_TORSO,
    FINGERS,
    pointing_down,
    set_base,
    set_joints,
    settle,
    solve_ik,
    step_toward,
)

os.environ.setdefault("MUJOCO_GL", "egl")

from sim_bridge.ros_bridge import DEPTH_RANGE
from sim_bridge.scenario import load_scenario
from sim_bridge.sensors import CameraRenderer, LaserScanner
from sim_bridge.snapshot import place_robot
from sim_bridge.tags import tag_dictionary
from sim_bridge.world import build_world

# robot.md §1, restated here independently of sim_bridge/tiago.py.
FACT_LIMITS = {
    "torso_lift_joint": (0.0, 0.35),
    "head_1_joint": (-1.309, 1.309),
    "head_2_joint": (-1.0472, 0.7854),
    "arm_1_joint": (0.0, 2.74889),
    "arm_2_joint": (-1.5708, 1.09083),
    "arm_3_joint": (-3.53429, 1.5708),
    "arm_4_joint": (-0.39270, 2.35619),
    "arm_5_joint": (-2.0944, 2.0944),
    "arm_6_joint": (-1.41372, 1.41372),
    "arm_7_joint": (-2.0944, 2.0944),
    "gripper_right_finger_joint": (0.0, 0.045),
    "gripper_left_finger_joint": (0.0, 0.045),
}
FACT_FRAMES = (
    "base_footprint", "base_link", "base_laser_link", "torso_lift_link", "head_1_link",
    "head_2_link", "xtion_link", "xtion_rgb_frame", "xtion_rgb_optical_frame",
    "xtion_depth_optical_frame", *(f"arm_{i}_link" for i in range(1, 8)), "arm_tool_link",
    "gripper_link", "gripper_left_finger_link", "gripper_right_finger_link",
    "gripper_grasping_frame",
)  # fmt: skip
# robot.md §2: (arm_7 origin, gripper_grasping_frame) in base_footprint.
FACT_FK = {
    "zero": ([0.0] * 8, (0.114, -0.7345, 0.7065), (0.114, -0.9218, 0.7065)),
    "home": ([0.15, 0.20, -1.34, -0.20, 1.94, -1.57, 1.37, 0.0],
             (0.150, 0.157, 0.573), (0.142, 0.168, 0.760)),
    "unfold_arm": ([0.30, 0.21, -0.2, -2.2, 1.15, -1.57, 0.2, 0.0],
                   (0.475, -0.526, 1.087), (0.632, -0.556, 1.184)),
}  # fmt: skip
TABLE_TOP = 0.775


@pytest.fixture(scope="module")
def world():
    return build_world(load_scenario())


def test_model_compiles_in_under_a_second_with_the_facts_names_and_limits():
    start = time.perf_counter()
    world = build_world(load_scenario())
    elapsed = time.perf_counter() - start
    assert elapsed < 1.0, f"building and compiling took {elapsed:.2f} s"
    model = world.model
    for name, (low, high) in FACT_LIMITS.items():
        assert model.joint(name).range == pytest.approx([low, high], abs=1e-6), name
        assert model.actuator(f"{name}_position").ctrlrange == pytest.approx([low, high])
    for frame in FACT_FRAMES:
        assert model.body(frame).name == frame
    # The optical frame looks along +z; MuJoCo's camera along its -z: z_optical = -z_camera.
    data = world.make_data()
    optical = data.body("xtion_rgb_optical_frame").xmat.reshape(3, 3)
    camera = data.cam("xtion_rgb").xmat.reshape(3, 3)
    assert optical[:, 2] == pytest.approx(-camera[:, 2], abs=1e-9)
    fy = 240.0 / math.tan(math.radians(model.cam("xtion_rgb").fovy[0]) / 2)
    assert fy == pytest.approx(522.19, abs=0.01)


@pytest.mark.parametrize("config", list(FACT_FK))
def test_forward_kinematics_matches_the_facts(world, config):
    values, arm_7, grasp = FACT_FK[config]
    data = world.make_data()
    set_base(world.model, data, 0.0, 0.0, 0.0)
    set_joints(world.model, data, dict(zip(ARM_TORSO, values, strict=True)))
    base = data.body("base_footprint")
    rotation = base.xmat.reshape(3, 3)
    for frame, expected in (("arm_7_link", arm_7), ("gripper_grasping_frame", grasp)):
        position = rotation.T @ (data.body(frame).xpos - base.xpos)
        assert np.linalg.norm(position - expected) < 0.01, f"{frame} at {position}"


def test_start_pose_has_no_self_contact(world):
    data = world.make_data()
    mujoco.mj_forward(world.model, data)
    robot_bodies = {world.model.body(f).id for f in FACT_FRAMES} | {
        world.model.body("base_link").id
    }
    for contact in data.contact[: data.ncon]:
        bodies = {world.model.geom_bodyid[contact.geom1], world.model.geom_bodyid[contact.geom2]}
        assert not bodies <= robot_bodies, f"self-contact at start: {bodies}"


def test_objects_settle_and_stay_within_a_millimetre(world):
    model, data = world.model, world.make_data()
    settle(model, data, 1.0)
    names = list(world.object_bodies.values())
    before = {n: data.body(n).xpos.copy() for n in names}
    settle(model, data, 10.0)
    for name in names:
        drift = np.linalg.norm(data.body(name).xpos - before[name])
        assert drift < 1e-3, f"{name} moved {drift * 1000:.2f} mm in 10 s"
        assert data.body(name).xpos[2] > TABLE_TOP, f"{name} fell off the table"


@pytest.mark.parametrize(
    ("pose", "must_see"),
    [((7.55, -2.0, -90.0), {3, 4}), ((8.10, -2.0, -90.0), {1}), ((7.72, -4.0, 90.0), {2})],
)
def test_tags_in_view_from_pick_poses_decode(world, pose, must_see):
    data = world.make_data()
    place_robot(world, data, pose[0], pose[1], math.radians(pose[2]), (0.0, -0.65))
    renderer = CameraRenderer(world.model)
    image = renderer.rgb(data)
    expected = {i for i in world.object_bodies if world.tag_in_view(data, renderer.intrinsics(), i)}
    renderer.close()
    assert must_see <= expected, f"pick pose {pose} should have {must_see} in view: {expected}"
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    detector = cv2.aruco.ArucoDetector(tag_dictionary(), params)
    _, ids, _ = detector.detectMarkers(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
    decoded = set() if ids is None else set(ids.ravel().tolist())
    assert expected <= decoded, f"in view {sorted(expected)}, decoded {sorted(decoded)}"


def _ray_box_2d(origin, direction, centre, half, yaw) -> float:
    """Distance along a 2-D ray to an oriented rectangle (slab method), inf if missed."""
    c, s = math.cos(yaw), math.sin(yaw)
    rotation = np.array([[c, s], [-s, c]])
    o, d = rotation @ (origin - centre), rotation @ direction
    t_near, t_far = -math.inf, math.inf
    for axis in range(2):
        if abs(d[axis]) < 1e-12:
            if abs(o[axis]) > half[axis]:
                return math.inf
            continue
        t1, t2 = sorted(((-half[axis] - o[axis]) / d[axis], (half[axis] - o[axis]) / d[axis]))
        t_near, t_far = max(t_near, t1), min(t_far, t2)
    return t_near if t_near <= t_far and t_near > 0 else math.inf


def _ray_circle(origin, direction, centre, radius) -> float:
    rel = origin - centre
    b = float(np.dot(rel, direction))
    disc = b * b - (float(np.dot(rel, rel)) - radius**2)
    if disc < 0:
        return math.inf
    t = -b - math.sqrt(disc)
    return t if t > 0 else math.inf


def test_laser_from_the_start_pose_sees_the_walls_at_their_true_distances(world):
    """Every beam against an independent 2-D ray cast of the room's walls and furniture."""
    data = world.make_data()
    scanner = LaserScanner(world.model)
    ranges = scanner.scan(data)
    room, scenario = world.room, world.scenario
    laser = data.site("base_laser")
    origin = laser.xpos[:2].copy()
    heading = math.atan2(laser.xmat[3], laser.xmat[0])
    thickness = room.wall_thickness
    checked = 0
    for angle, measured in zip(scanner.spec.angles, ranges, strict=True):
        direction = np.array([math.cos(heading + angle), math.sin(heading + angle)])
        hits = [
            _ray_box_2d(
                origin,
                direction,
                np.array([(x1 + x2) / 2, (y1 + y2) / 2]),
                ((math.hypot(x2 - x1, y2 - y1) + thickness) / 2, thickness / 2),
                math.atan2(y2 - y1, x2 - x1),
            )
            for x1, y1, x2, y2 in room.walls.values()
        ]
        hits += [
            _ray_circle(origin, direction, np.array(c), room.cone["radius"]) for c in scenario.cones
        ]
        hits += [
            _ray_circle(origin, direction, np.array([t.x, t.y]), room.delivery_table["radius"])
            for t in scenario.delivery_tables
        ]
        column = np.array(room.pick_table["column_size"]) / 2
        hits.append(_ray_box_2d(origin, direction, np.array(scenario.pick_table), column, 0.0))
        expected = min(hits)
        if expected < scanner.spec.range_max:
            assert abs(measured - expected) < 0.02, f"beam {angle:+.3f}: {measured} vs {expected}"
            checked += 1
        else:
            assert math.isinf(measured)
    assert checked > 600
    # The corridor: straight ahead the beams run ~9 m down it; sideways the start room's walls.
    assert ranges[len(ranges) // 2] > 5.0


@pytest.mark.parametrize("tag_id", [1, 2, 3])
def test_the_closed_gripper_lifts_and_carries_each_object_without_a_weld(world, tag_id):
    """Friction alone: grasp on the table, lift 10 cm, brake and accelerate the base at 1 m/s²."""
    model, data = world.model, world.make_data()
    name = world.object_bodies[tag_id]
    spec = world.catalog[tag_id]
    base_x, base_y, base_yaw = 7.9, -2.08, -math.pi / 2
    set_base(model, data, base_x, base_y, base_yaw)
    for other_id, body in world.object_bodies.items():  # clear the table around the target
        if other_id != tag_id:
            address = model.joint(f"{body}_joint").qposadr[0]
            data.qpos[address : address + 3] = [20.0 + other_id, 20.0, 0.5]
    target = np.array([base_x, base_y - 0.55])
    # The fingers close on flat faces: the hexagon's flats, the triangle's end faces.
    object_yaw = math.pi / 2 if spec.shape == "triangular_prism" else 0.0
    address = model.joint(f"{name}_joint").qposadr[0]
    data.qpos[address : address + 3] = [*target, TABLE_TOP + spec.height / 2]
    data.qpos[address + 3 : address + 7] = [
        math.cos(object_yaw / 2),
        0,
        0,
        math.sin(object_yaw / 2),
    ]
    mujoco.mj_forward(model, data)

    home = {n: data.qpos[model.joint(n).qposadr[0]] for n in ARM_TORSO}
    down = pointing_down(-math.pi / 2)
    fingertip_clearance = 0.012  # pad tips this far above the table top
    grasp_z = TABLE_TOP + fingertip_clearance + 0.10  # the pads end 0.10 beyond the frame
    above = solve_ik(
        model, data, "gripper_grasping_frame", np.array([*target, grasp_z + 0.08]), down, home
    )
    grasp = solve_ik(
        model, data, "gripper_grasping_frame", np.array([*target, grasp_z]), down, above
    )
    lifted = solve_ik(
        model, data, "gripper_grasping_frame", np.array([*target, grasp_z + 0.10]), down, grasp
    )
    set_joints(model, data, {**above, **dict.fromkeys(FINGERS, 0.044)})
    settle(model, data, 0.5)
    step_toward(model, data, grasp, 1.5)
    settle(model, data, 0.3)
    resting = data.body(name).xpos.copy()
    step_toward(model, data, dict.fromkeys(FINGERS, 0.0), 1.0)
    settle(model, data, 0.5)
    fingers = [data.qpos[model.joint(f).qposadr[0]] for f in FINGERS]
    assert all(0.01 < q < 0.03 for q in fingers), f"fingers did not stall on the object: {fingers}"

    def in_gripper() -> np.ndarray:
        gripper = data.body("gripper_link")
        return gripper.xmat.reshape(3, 3).T @ (data.body(name).xpos - gripper.xpos)

    held = in_gripper()
    step_toward(model, data, lifted, 2.0)
    settle(model, data, 0.5)
    rise = data.body(name).xpos[2] - resting[2]
    assert rise == pytest.approx(0.10, abs=0.005), f"object rose {rise:.3f} m"
    worst = 0.0
    vx, vy = model.actuator("base_x_joint_velocity").id, model.actuator("base_y_joint_velocity").id
    for acceleration in (-1.0, 1.0, 1.0, -1.0):  # back off, stop, go forward, stop: 0.5 s each
        for _ in range(int(0.5 / model.opt.timestep)):
            speed = data.ctrl[vx] * math.cos(base_yaw) + data.ctrl[vy] * math.sin(base_yaw)
            speed += acceleration * model.opt.timestep
            data.ctrl[vx], data.ctrl[vy] = speed * math.cos(base_yaw), speed * math.sin(base_yaw)
            mujoco.mj_step(model, data)
            worst = max(worst, float(np.linalg.norm(in_gripper() - held)))
    assert worst < 0.005, f"object slipped {worst * 1000:.1f} mm in the gripper"
    assert not data.eq_active.any(), "no weld may be active in this test"


def test_attach_keeps_the_relative_pose_and_detach_releases(world):
    model, data = world.model, world.make_data()
    name = world.object_bodies[3]
    set_base(model, data, 7.52, -1.96, -math.pi / 2)
    home = {n: data.qpos[model.joint(n).qposadr[0]] for n in ARM_TORSO}
    cube = data.body(name).xpos.copy()

    def above_cube(height: float, seed: dict) -> dict:
        target = cube + np.array([0.0, 0.0, height])
        down = pointing_down(-math.pi / 2)
        return solve_ik(model, data, "gripper_grasping_frame", target, down, seed)

    near = above_cube(0.15, home)
    set_joints(model, data, near)
    settle(model, data, 0.2)
    gripper = data.body("gripper_link")
    offset = gripper.xmat.reshape(3, 3).T @ (data.body(name).xpos - gripper.xpos)
    world.attach(data, name)
    step_toward(model, data, above_cube(0.20, near), 1.0)
    settle(model, data, 0.5)
    moved = gripper.xmat.reshape(3, 3).T @ (data.body(name).xpos - gripper.xpos)
    assert np.linalg.norm(moved - offset) < 0.003
    assert data.body(name).xpos[2] > cube[2] + 0.04, "the welded cube did not rise with the arm"
    world.detach(data, name)
    settle(model, data, 1.0)
    assert data.body(name).xpos[2] == pytest.approx(cube[2], abs=0.005), (
        "detached cube did not drop"
    )


def test_objects_at_rest_sleep_and_wake_when_moved(world):
    """Resting objects leave the physics step (no contacts computed); a teleported one wakes,
    moves and comes to rest where it was put."""
    from sim_bridge.simulation import Simulation

    sim = Simulation(world)
    sim.step(1000)
    objects = list(world.object_bodies.values())
    trees = [sim.model.body_treeid[sim.model.body(name).id] for name in objects]
    assert all(sim.data.tree_asleep[t] >= 0 for t in trees), sim.data.tree_asleep
    assert sim.data.ncon == 0
    name = world.object_bodies[3]
    start = sim.model_pose(name)[0]
    target = start + np.array([0.05, 0.0, 0.002])
    sim.set_model_pose(name, target, (1.0, 0.0, 0.0, 0.0))
    sim.step(1000)
    rested = sim.model_pose(name)[0]
    assert np.linalg.norm(rested[:2] - target[:2]) < 0.001, rested
    assert rested[2] == pytest.approx(start[2], abs=0.001)  # dropped the 2 mm onto the table


def test_the_render_process_renders_only_the_images_asked_for(world):
    from sim_bridge.render_process import STREAMS, RenderProcess

    data = mujoco.MjData(world.model)
    mujoco.mj_forward(world.model, data)
    camera = RenderProcess(world.model, decimation=4)
    try:
        assert camera.wait_ready()
        frames = {}
        for wanted in (STREAMS, ("depth",), ("rgb",), ("depth_decimated",)):
            assert camera.submit(data, wanted)
            assert camera.wait_done(30.0)
            stamp, images = camera.collect()
            assert stamp == data.time
            assert set(images) == set(wanted)
            frames[wanted] = images
        every = frames[STREAMS]
        assert every["rgb"].std() > 10 and np.nanmin(every["depth"]) > 0.0  # a real picture
        # RGB and depth together come from one pass, each alone from its own: the same pixels,
        # but where the sky box is (its depth in the colour pass, the far plane's in the depth
        # pass: both beyond the Xtion's range, which the bridge publishes as NaN)
        assert np.array_equal(frames[("rgb",)]["rgb"], every["rgb"])
        alone, together = frames[("depth",)]["depth"], every["depth"]
        in_range = alone <= DEPTH_RANGE[1]
        assert in_range.mean() > 0.5 and np.array_equal(alone[in_range], together[in_range])
        assert (together[~in_range] > DEPTH_RANGE[1]).all()
        decimated = frames[("depth_decimated",)]["depth_decimated"]
        assert decimated.shape == (camera.height // 4, camera.width // 4)
        assert camera.decimated_intrinsics[0, 0] == pytest.approx(camera.intrinsics[0, 0] / 4)
        # A decimated pixel's centre is the full frame's at 4 i + 1.5: it sees what they see
        # (away from depth edges, where the two images sample either side).
        full = alone[1::4, 1::4][: decimated.shape[0], : decimated.shape[1]]
        assert np.nanmedian(np.abs(decimated - full)) < 0.01
        with pytest.raises(ValueError, match="unknown camera streams"):
            camera.submit(data, ("ir",))
    finally:
        camera.close()


@pytest.mark.parametrize("delay", [0.0, 0.01, 0.05])
def test_a_render_process_killed_mid_frame_never_blocks_the_bridge(world, delay):
    """The child shares no lock with the parent: killed at any moment (here ``delay`` s into
    a frame), the parent's calls return at once, with no frame and the exit code."""
    from sim_bridge.render_process import STREAMS, RenderProcess

    data = mujoco.MjData(world.model)
    mujoco.mj_forward(world.model, data)
    camera = RenderProcess(world.model, decimation=4)
    try:
        assert camera.wait_ready()
        assert camera.submit(data, STREAMS)
        time.sleep(delay)
        os.kill(camera.pid, signal.SIGKILL)
        began = time.monotonic()
        while camera.exitcode is None and time.monotonic() - began < 10.0:
            time.sleep(0.01)
        assert camera.exitcode == -signal.SIGKILL
        camera.wait_done(1.0)
        camera.collect()  # a frame finished before the kill, or none: either returns
        assert camera.collect() is None and not camera.submit(data, STREAMS)
    finally:
        camera.close()
    assert time.monotonic() - began < 10.0
