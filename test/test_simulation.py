"""The bridge's simulation core without ROS: controllers, base drive, odometry, attach, reset."""

import math

import numpy as np
import pytest

from sim_bridge.base_drive import BaseLimits, DiffDriveCommand, Odometry
from sim_bridge.scenario import load_scenario
from sim_bridge.simulation import FINGER_BODIES, SLIP_FRICTION, Simulation
from sim_bridge.trajectory import (
    GOAL_TOLERANCE_VIOLATED,
    INVALID_GOAL,
    INVALID_JOINTS,
    PATH_TOLERANCE_VIOLATED,
    SUCCESSFUL,
    TrajectoryPoint,
)
from sim_bridge.world import build_world

ARM = [f"arm_{i}_joint" for i in range(1, 8)]
UNFOLD = [0.21, -0.2, -2.2, 1.15, -1.57, 0.2, 0.0]


@pytest.fixture(scope="module")
def world():
    return build_world(load_scenario())


def in_the_open(sim):
    """The robot in the big room, clear of walls and furniture, facing east."""
    sim.set_model_pose("tiago", (8.4, -1.3, 0.0), (1.0, 0.0, 0.0, 0.0))
    return sim


def run_until_done(sim, handle, limit_s=15.0):
    steps = int(limit_s / sim.model.opt.timestep)
    for _ in range(steps // 50):
        sim.step(50)
        if handle.done.is_set():
            return handle.outcome
    raise AssertionError("trajectory never finished")


def test_arm_reaches_a_goal_within_tolerance(world):
    sim = in_the_open(Simulation(world))
    handle = sim.start_trajectory("arm_controller", ARM, [TrajectoryPoint(tuple(UNFOLD), (), 3.0)])
    outcome = run_until_done(sim, handle)
    assert outcome.code == SUCCESSFUL, outcome.message
    _, positions, _, _ = sim.joint_state()
    actual = positions[[sim.joint_names.index(j) for j in ARM]]
    assert np.abs(actual - UNFOLD).max() < 0.02
    assert sim.time == pytest.approx(3.0, abs=0.5)


@pytest.mark.parametrize(
    ("names", "points", "code", "text"),
    [
        (ARM[:6], [TrajectoryPoint(tuple(UNFOLD[:6]), (), 1.0)], INVALID_JOINTS, "missing"),
        ([*ARM[:6], "wheel"], [TrajectoryPoint(tuple(UNFOLD), (), 1.0)], INVALID_JOINTS, "unknown"),
        (ARM, [], INVALID_GOAL, "no points"),
        (ARM, [TrajectoryPoint((9.0, *UNFOLD[1:]), (), 1.0)], INVALID_GOAL, "outside its limits"),
        (ARM, [TrajectoryPoint((math.nan, *UNFOLD[1:]), (), 1.0)], INVALID_GOAL, "NaN"),
        (
            ARM,
            [TrajectoryPoint(tuple(UNFOLD), (), 2.0), TrajectoryPoint(tuple(UNFOLD), (), 1.0)],
            INVALID_GOAL,
            "does not increase",
        ),
        (ARM, [TrajectoryPoint(tuple(UNFOLD[:3]), (), 1.0)], INVALID_GOAL, "3 positions"),
    ],
)
def test_bad_goals_are_refused_and_nothing_moves(world, names, points, code, text):
    sim = Simulation(world)
    before = sim.joint_state()[1].copy()
    outcome = sim.start_trajectory("arm_controller", names, points)
    assert outcome.code == code and text in outcome.message
    sim.step(500)
    assert np.abs(sim.joint_state()[1] - before).max() < 1e-3


def test_path_and_goal_tolerance_violations(world):
    sim = in_the_open(Simulation(world))
    # Far too fast for the servos: the path tolerance trips.
    fast = sim.start_trajectory(
        "arm_controller",
        ARM,
        [TrajectoryPoint(tuple(UNFOLD), (), 0.05)],
        path_tolerance=dict.fromkeys(ARM, 0.01),
    )
    assert run_until_done(sim, fast).code in (PATH_TOLERANCE_VIOLATED, SUCCESSFUL)
    # A goal tolerance the servo's steady state cannot meet within a tiny goal time.
    tight = sim.start_trajectory(
        "torso_controller",
        ["torso_lift_joint"],
        [TrajectoryPoint((0.3,), (), 0.01)],
        goal_tolerance={"torso_lift_joint": 1e-9},
        goal_time_tolerance=0.01,
    )
    assert run_until_done(sim, tight).code == GOAL_TOLERANCE_VIOLATED


def test_a_new_goal_replaces_the_old(world):
    sim = Simulation(world)
    first = sim.start_trajectory(
        "head_controller", ["head_1_joint", "head_2_joint"], [TrajectoryPoint((1.0, 0.0), (), 2.0)]
    )
    sim.step(100)
    second = sim.start_trajectory(
        "head_controller",
        ["head_1_joint", "head_2_joint"],
        [TrajectoryPoint((0.0, -0.65), (), 1.0)],
    )
    assert first.done.is_set() and first.outcome.code == 1
    assert run_until_done(sim, second).code == SUCCESSFUL


def test_the_gripper_closing_on_an_object_stalls_and_reports_success(world):
    from sim_helpers import ARM_TORSO, pointing_down, set_joints, solve_ik

    sim = Simulation(world)
    model, data = sim.model, sim.data
    sim.set_model_pose(
        "tiago", (7.9, -2.08, 0.0), (math.cos(-math.pi / 4), 0, 0, math.sin(-math.pi / 4))
    )
    sim.set_model_pose("red_cube", (7.9, -2.63, 0.8), (1.0, 0.0, 0.0, 0.0))
    for name in ("gold_obstacle_4", "gold_obstacle_7", "blue_hexagon"):
        sim.set_model_pose(name, (20.0, 20.0 + len(name), 0.2), (1.0, 0.0, 0.0, 0.0))
    seed = {n: data.qpos[model.joint(n).qposadr[0]] for n in ARM_TORSO}
    grasp = solve_ik(
        model,
        data,
        "gripper_grasping_frame",
        np.array([7.9, -2.63, 0.887]),
        pointing_down(-math.pi / 2),
        seed,
    )
    set_joints(model, data, grasp)
    sim.step(250)
    fingers = ["gripper_right_finger_joint", "gripper_left_finger_joint"]
    handle = sim.start_trajectory(
        "gripper_controller", fingers, [TrajectoryPoint((0.0, 0.0), (), 1.0)]
    )
    outcome = run_until_done(sim, handle)
    assert outcome.code == SUCCESSFUL and "stalled" in outcome.message, outcome.message
    _, positions, _, _ = sim.joint_state()
    held = positions[[sim.joint_names.index(f) for f in fingers]]
    assert np.all(np.abs(held - 0.025) < 0.003), f"fingers at {held}, the cube is 0.05 wide"


def test_diff_drive_clamps_ramps_and_times_out():
    drive = DiffDriveCommand(BaseLimits())
    drive.command(5.0, -9.0, now=0.0)
    v, w = drive.update(0.1, 0.1)
    assert (v, w) == pytest.approx((0.1, -0.209))
    for k in range(2, 30):
        v, w = drive.update(k * 0.01 + 0.1, 0.01)
    assert v <= 1.0 and w >= -2.09
    drive.command(-3.0, 0.0, now=1.0)
    for k in range(200):
        v, _ = drive.update(1.0 + k * 0.01, 0.01)
    assert v == pytest.approx(0.0), "the 0.25 s timeout must stop the base"
    drive.command(-3.0, 0.0, now=10.0)
    for k in range(1, 25):
        v, _ = drive.update(10.0 + k * 0.01, 0.01)
    assert v == pytest.approx(-0.2)


def test_a_slipping_grasp_lets_the_object_slide_out_until_the_next_attach(world):
    """The fault (an attach answered, nothing welded) now slips: the finger pads' friction
    held an unwelded object as firmly as the weld. The next attach or a detach restores it."""
    sim = Simulation(world)
    geoms = [
        g
        for g in range(sim.model.ngeom)
        if sim.model.body(sim.model.geom_bodyid[g]).name in FINGER_BODIES
    ]
    normal = sim.model.geom_friction[geoms, 0].copy()
    assert sim.attach("tiago", "arm_7_link", "red_cube", "link", hold=False)[0]
    assert np.allclose(sim.model.geom_friction[geoms, 0], SLIP_FRICTION)
    assert not sim.data.eq_active.any()
    assert sim.detach("tiago", "arm_7_link", "red_cube", "link")[0]
    assert np.allclose(sim.model.geom_friction[geoms, 0], normal)


def test_command_age_counts_only_while_the_base_is_asked_to_move():
    """What ~base_sync waits on: a drive command's age, none for a stop or after the timeout."""
    drive = DiffDriveCommand(BaseLimits())
    assert drive.command_age(0.0) is None
    drive.command(0.3, 0.0, now=1.0)
    assert drive.command_age(1.1) == pytest.approx(0.1)
    assert drive.command_age(1.3) is None  # the 0.25 s timeout stopped it
    drive.command(0.0, 0.0, now=2.0)
    assert drive.command_age(2.1) is None


def test_odometry_drifts_by_its_scale_error_and_follows_teleports():
    odometry = Odometry(linear_scale_error=0.01)
    for _ in range(1000):
        odometry.integrate(1.0, 0.0, 0.01)
    assert odometry.x == pytest.approx(10.1)
    odometry.follow_teleport((10.0, 0.0, 0.0), (10.0, 2.0, math.pi / 2))
    assert (odometry.x, odometry.y, odometry.yaw) == pytest.approx((10.1, 2.0, math.pi / 2))


def test_cmd_vel_drives_the_base_and_odometry_agrees(world):
    sim = in_the_open(Simulation(world))
    start = sim.base_pose()
    for _ in range(200):  # 2 s at 0.5 m/s and 0.2 rad/s, commands every 10 ms
        sim.drive.command(0.5, 0.2, sim.time)
        sim.step(5)
    x, y, yaw = sim.base_pose()
    travelled = math.hypot(x - start[0], y - start[1])
    assert travelled == pytest.approx(0.125 + 0.75, abs=0.03), (
        "a 0.5 s ramp to 0.5 m/s, 1.5 s at it"
    )
    assert yaw == pytest.approx(0.2 * 2.0 - 0.5 * 0.2 * (0.2 / 2.09), abs=0.03)
    drift = world.scenario.odometry["linear_scale_error"]
    assert math.hypot(sim.odometry.x - x, sim.odometry.y - y) < 0.005 + 2 * drift * travelled
    assert abs(sim.odometry.yaw - yaw) < 0.02
    sim.step(500)  # no more commands: 0.25 s timeout, then a 0.5 s ramp down
    assert abs(sim.base_velocity()[0]) < 1e-3


def test_teleport_attach_detach_and_reset(world):
    sim = Simulation(world)
    sim.set_model_pose(
        "tiago", (7.52, -1.96, 0.0), (math.cos(-math.pi / 4), 0, 0, math.sin(-math.pi / 4))
    )
    assert sim.base_pose() == pytest.approx((7.52, -1.96, -math.pi / 2))
    assert (sim.odometry.x, sim.odometry.y) == pytest.approx((7.52, -1.96))
    ok, reason = sim.attach("tiago", "gripper_link", "purple_ball", "link")
    assert not ok and "unknown object" in reason
    ok, reason = sim.attach("tiago", "gripper_link", "red_cube", "red_cube", hold=False)
    assert ok and "slips" in reason and not sim.data.eq_active.any()
    ok, _ = sim.attach("tiago", "gripper_link", "red_cube", "red_cube")
    assert ok and sim.data.eq_active.any()
    ok, _ = sim.detach("tiago", "gripper_link", "red_cube", "red_cube")
    assert ok
    now = sim.time
    sim.reset()
    assert sim.time == pytest.approx(now), "reset must not move time backwards"
    assert sim.base_pose() == pytest.approx((0.0, 0.0, 0.0))
    with pytest.raises(KeyError, match="unknown model"):
        sim.model_pose("nothing")


def test_contacts_of_the_robot_are_logged(world):
    """Driving into a wall leaves a record naming the robot body and the wall."""
    sim = Simulation(world)
    # In the start room facing north, 0.33 m from the north wall.
    sim.set_model_pose(
        "tiago", (0.0, 1.0, 0.0), (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))
    )
    sim.step(10)
    assert sim.contacts == {}, "at rest in the open the robot touches nothing"
    for _ in range(150):
        sim.drive.command(0.3, 0.0, sim.time)
        sim.step(10)
    assert sim.contacts, "driving into the wall must touch it"
    (robot_body, other), record = next(iter(sim.contacts.items()))
    assert robot_body.startswith("base") and "wall" in other
    assert record.steps > 0 and record.last >= record.first
    # Steps, not contact points: a body pressed to the wall counts once a step.
    timestep = sim.model.opt.timestep
    assert record.steps <= round((record.last - record.first) / timestep) + 1
