"""Manipulation cores without ROS: planning scene, IK, OMPL planning, Cartesian lines, timing,
grasp candidates, scene building, and the pick/place sequence on the bare simulator."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from sim_bridge.tiago import robot_description_xml
from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.models.planning_scene import CollisionObject, PlanningScene
from tiago_routine.operations.arm_interface import ManipulationError
from tiago_routine.operations.arm_model import ArmModel
from tiago_routine.operations.arm_route import Held, Motion, distance_to_path, way_back
from tiago_routine.operations.grasps import (
    FingerGeometry,
    GraspSettings,
    Pose,
    grasp_candidates,
    place_candidates,
)
from tiago_routine.operations.inverse_kinematics import IkError, IkSettings, pose_error, solve_ik
from tiago_routine.operations.manipulation_planner import ManipulationPlanner
from tiago_routine.operations.manipulation_scene import (
    PICK_TABLE,
    Detection,
    SceneError,
    SceneSettings,
    delivery_scene,
    find_delivery_tables,
    find_table_column,
    laser_obstacles,
    pick_scene,
    table_disc,
    table_slab,
)
from tiago_routine.operations.manipulation_settings import Figures, ManipulationConfig
from tiago_routine.operations.motion_planning import (
    JointPlanner,
    MotionPlanningError,
    PlannerSettings,
    cartesian_path,
)
from tiago_routine.operations.objects_manipulator import ObjectsManipulator
from tiago_routine.operations.trajectory_timing import time_parameterize
from tiago_routine.util.circle import Circle
from tiago_routine.util.paths import config_file

CONFIG = yaml.safe_load(config_file("manipulation.yaml").read_text())
JOINTS = CONFIG["group"]["joints"]
HOME = np.array(CONFIG["named_poses"]["home"])
OPEN = dict.fromkeys(CONFIG["gripper"]["joints"], CONFIG["gripper"]["open"])
TOOL = CONFIG["group"]["tool_frame"]
HEAD_DOWN = (0.0, -0.65)  # Node B's view of the table (pan, tilt)

SELF_GRAZE = 5e-4  # m: a self-contact this shallow between planner checks is contact noise


@pytest.fixture(scope="module")
def xml():
    return robot_description_xml()


@pytest.fixture(scope="module")
def arm(xml):
    return ArmModel(PlanningScene().compile(xml), JOINTS, TOOL, OPEN)


@pytest.fixture(scope="module")
def catalog():
    return load_catalog()


def down(yaw: float) -> np.ndarray:
    return Rotation.from_euler("z", yaw).as_matrix() @ np.array(
        [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
    )


def test_limits_and_velocities_come_from_the_description(arm):
    assert arm.joints == tuple(JOINTS)
    assert arm.upper[0] == pytest.approx(0.35) and arm.velocity[0] == pytest.approx(0.07)
    assert arm.velocity[1] == pytest.approx(1.95) and arm.velocity[7] == pytest.approx(1.76)
    assert arm.collisions(HOME) == []


def test_ik_solves_random_reachable_poses_within_2_mm_and_1_degree(arm):
    rng = np.random.default_rng(1)
    settings = IkSettings.from_config(CONFIG["ik"])
    solved = tried = 0
    while tried < 100:
        q = rng.uniform(arm.lower, arm.upper)
        if arm.collisions(q):
            continue
        tried += 1
        position, rotation = arm.forward(q)
        try:
            solution = solve_ik(arm, position, rotation, [HOME], settings, rng)
        except IkError:  # counted as a miss
            continue
        distance, angle = pose_error(arm, solution, position, rotation)
        assert distance <= 0.002 and angle <= math.radians(1.0)
        assert np.all(solution >= arm.lower) and np.all(solution <= arm.upper)
        assert arm.collisions(solution) == []
        solved += 1
    assert solved >= 99, f"{solved} of {tried} solved"


def test_the_reach_bound_holds_every_pose_and_refuses_a_far_one_at_once(arm):
    rng = np.random.default_rng(2)
    for _ in range(300):
        assert arm.beyond_reach(arm.forward(rng.uniform(arm.lower, arm.upper))[0]) <= 1e-9
    with pytest.raises(IkError, match="mm beyond the arm's reach"):
        solve_ik(arm, np.array([1.6, 0.0, 0.8]), down(0.0), [HOME], IkSettings(), rng)
    assert arm.beyond_reach(np.array([0.6, 0.0, 0.95])) < 0  # the safe pose's neighbourhood


def test_ik_rejects_colliding_solutions_and_says_so(xml):
    scene = PlanningScene()
    scene.add(CollisionObject("wall", "box", (0.02, 0.5, 0.5), (0.55, 0.0, 1.0)))
    blocked = ArmModel(scene.compile(xml), JOINTS, TOOL, OPEN)
    with pytest.raises(IkError, match=r"collides|no IK solution"):
        solve_ik(
            blocked, np.array([0.55, 0.0, 1.0]), down(0.0), [HOME], IkSettings(seeds=4),
            np.random.default_rng(0),
        )  # fmt: skip


def test_attached_object_moves_with_the_arm_and_collides(xml):
    scene = PlanningScene()
    scene.add(CollisionObject("slab", "box", (0.3, 0.3, 0.02), (0.6, 0.0, 0.70)))
    # Hanging below the fingertips (gripper_link's -z): it meets the slab before they do.
    cube = CollisionObject("cube", "box", (0.03, 0.03, 0.03), (0.0, 0.0, -0.26))
    scene.attach(cube, "gripper_link")
    model = ArmModel(scene.compile(xml), JOINTS, TOOL, OPEN)
    rng = np.random.default_rng(0)
    above = solve_ik(model, np.array([0.6, 0.0, 0.95]), down(0.0), [HOME], IkSettings(), rng)
    assert model.collisions(above) == []
    # The tool 8 cm lower puts the held cube (not the fingers) into the slab.
    lower = solve_ik(ArmModel(PlanningScene().compile(xml), JOINTS, TOOL, OPEN),
                     np.array([0.6, 0.0, 0.87]), down(0.0), [above], IkSettings(), rng)  # fmt: skip
    hits = {(c.first, c.second) for c in model.collisions(lower)}
    assert hits == {("slab", "cube")} or hits == {("cube", "slab")}, hits


def test_ompl_plans_around_an_obstacle_and_every_step_is_free(xml):
    """Planned against the scene with its clearance, re-checked densely against the bare
    geometry: the post is never touched between the planner's discrete checks (the clearance's
    guarantee), and the arm grazes itself by no more than SELF_GRAZE there (its own links have
    no clearance: a CI run found 0.105 mm between two checks; OMPL is random: five plans)."""
    scene = PlanningScene()
    scene.add(CollisionObject("post", "box", (0.05, 0.05, 0.4), (0.55, -0.05, 0.75)))
    settings = PlannerSettings.from_config(CONFIG["planning"])
    assert settings.clearance > 0
    arm = ArmModel(scene.compile(xml, settings.clearance), JOINTS, TOOL, OPEN)
    exact = ArmModel(scene.compile(xml), JOINTS, TOOL, OPEN)
    rng = np.random.default_rng(2)
    planner = JointPlanner(arm, settings, 0.02)
    bounds = planner.lower, planner.upper
    right = solve_ik(arm, np.array([0.55, -0.35, 0.95]), down(0.0), [HOME], IkSettings(), rng,
                     frozenset(), *bounds)  # fmt: skip
    left = solve_ik(arm, np.array([0.55, 0.25, 0.95]), down(0.0), [right], IkSettings(), rng,
                    frozenset(), *bounds)  # fmt: skip
    for _ in range(5):
        result = planner.plan(right, left)
        assert np.allclose(result.waypoints[0], right) and np.allclose(result.waypoints[-1], left)
        for a, b in zip(result.waypoints[:-1], result.waypoints[1:], strict=True):
            for s in np.linspace(0, 1, 50):
                hits = exact.collisions(a + (b - a) * s)
                assert not [h for h in hits if "post" in (h.first, h.second)], hits
                assert all(h.depth < SELF_GRAZE for h in hits), hits
        assert result.planning_time < settings.timeout


RRT_PLANS = 5


def test_home_to_the_safe_pose_goes_over_the_table_through_a_named_via(xml):
    """At a pick pose (the table's edge 0.53 m ahead) the straight line from home to the safe
    pose goes through the table; with the config's via poses the plan is home -> via -> safe,
    free at every step, quicker to plan and to drive than RRTConnect's way round (than the
    median of its randomized plans: one of them may happen to be quicker)."""
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    settings = SceneSettings.from_config(CONFIG["scene"])
    scene = PlanningScene()
    scene.add(table_disc(np.array([0.53 + 0.913 / 2, 0.0]), 0.775, 0.913, settings))
    arm = ArmModel(scene.compile(xml, config.planner.clearance), JOINTS, TOOL, OPEN)
    exact = ArmModel(scene.compile(xml), JOINTS, TOOL, OPEN)
    bare = JointPlanner(arm, config.planner, config.limit_margin)
    safe = solve_ik(arm, config.safe_pick, down(0.0), [HOME], config.ik, np.random.default_rng(0),
                    frozenset(), bare.lower, bare.upper)  # fmt: skip
    assert not bare.motion_valid(HOME, safe)
    planner = JointPlanner(arm, config.planner, config.limit_margin, config.vias)
    velocity, acceleration = config.timing_limits(arm)
    for start, goal in ((HOME, safe), (safe, HOME)):
        result = planner.plan(start, goal)
        assert len(result.waypoints) == 3 and result.planning_time < 0.5
        for a, b in itertools.pairwise(result.waypoints):
            for s in np.linspace(0, 1, 100):
                assert exact.collisions(a + (b - a) * s) == []
        by_via = time_parameterize(result.waypoints, velocity, acceleration).duration
        by_rrt = [
            time_parameterize(bare.plan(start, goal).waypoints, velocity, acceleration).duration
            for _ in range(RRT_PLANS)
        ]
        assert by_via <= np.median(by_rrt) + 0.5, (by_via, by_rrt)


def test_a_move_stops_at_the_safe_pose_only_where_no_straight_line_or_via_is_free(xml):
    """The original's pick passes its safe pose twice; here a move stops there only when
    neither its straight line nor a named via is free, since every stop is a rest."""
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    planner = ManipulationPlanner(xml, config)
    scene = PlanningScene()
    scene.add(table_disc(np.array([0.53 + 0.913 / 2, 0.0]), 0.775, 0.913,
                         SceneSettings.from_config(CONFIG["scene"])))  # fmt: skip
    with_vias = planner.planner(scene, config.gripper_open)
    bare = JointPlanner(with_vias.arm, config.planner, config.limit_margin)
    safe = planner.safe(with_vias, config.safe_pick, [HOME])
    via = config.vias[0]
    direct = planner.plan_by(with_vias, via, safe, HOME, "moving home")
    assert np.array_equal(direct.waypoints, [via, HOME])  # the via's line home is free
    by_via = planner.plan_by(with_vias, safe, safe, HOME, "moving home")
    assert np.array_equal(by_via.waypoints, [safe, via, HOME])
    # Without the vias the way home from the safe pose's neighbour goes by the stop given.
    stopping = planner.plan_by(bare, safe, via, HOME, "moving home")
    assert np.array_equal(stopping.waypoints, [safe, via, HOME])
    assert not bare.motion_valid(safe, HOME)


@pytest.mark.parametrize("yaw_deg", [0.0, 3.0, -30.0])
def test_with_the_tables_yaw_the_slab_is_the_padded_square_else_the_disc(yaw_deg):
    """The slab at the table's yaw in the base frame is the real square, padded: its corners
    in, 3 cm beyond its padded sides out. Without the yaw it is the disc that holds the square
    at any yaw, 0.19 m nearer the robot at the middle of a side."""
    settings = SceneSettings.from_config(CONFIG["scene"])
    centre, half, top = np.array([0.53 + 0.913 / 2, 0.0]), 0.913 / 2, 0.775
    yaw = math.radians(yaw_deg)
    slab = table_slab(centre, top, 0.913, settings, yaw)
    axes = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])

    def at(u: float, v: float) -> np.ndarray:  # table coordinates, just under the top
        return np.array([*(centre + u * axes[0] + v * axes[1]), top - 0.01])

    assert slab.shape == "box"
    assert all(slab.contains(at(u, v)) for u in (-half, half) for v in (-half, half))
    beyond = half + settings.padding + 0.03
    assert not any(slab.contains(at(u, v)) for u, v in ((-beyond, 0), (beyond, 0), (0, beyond)))
    disc = table_slab(centre, top, 0.913, settings)
    assert disc.shape == "cylinder"
    assert disc.contains(np.array([centre[0] - half - 0.18, 0.0, top - 0.01]))


def test_clearance_counts_a_near_miss_and_names_the_gap(xml):
    """A block a few mm from the gripper: free for the exact check, a collision once the
    clearance exceeds the gap, reported with the gap."""
    free = ArmModel(PlanningScene().compile(xml), JOINTS, TOOL, OPEN)
    tool = np.array([0.6, 0.0, 0.95])
    exact = IkSettings(position_tolerance=1e-5, orientation_tolerance=1e-5)  # square on the block
    q = solve_ik(free, tool, down(0.0), [HOME], exact, np.random.default_rng(0))
    centre = tool + np.array([0.0, 0.0, -0.2])
    scene = PlanningScene()
    scene.add(CollisionObject("block", "box", (0.03, 0.03, 0.03), tuple(centre)))
    probe = scene.compile(xml, 0.2)
    gap = min(-c.depth for c in ArmModel(probe, JOINTS, TOOL, OPEN).collisions(q))
    assert 0.0 < gap < 0.2
    nearer = centre + np.array([0.0, 0.0, gap - 0.002])
    scene.add(replace(scene.objects["block"], position=tuple(nearer)))
    assert ArmModel(scene.compile(xml), JOINTS, TOOL, OPEN).collisions(q) == []
    near = ArmModel(scene.compile(xml, 0.003), JOINTS, TOOL, OPEN).collisions(q)
    assert near and all(c.second == "block" or c.first == "block" for c in near)
    assert max(c.depth for c in near) == pytest.approx(-0.002, abs=0.0005)
    assert "2.0 mm from" in str(max(near, key=lambda c: c.depth))  # the nearest


def test_planner_refuses_an_invalid_goal_with_the_reason(xml):
    scene = PlanningScene()
    scene.add(CollisionObject("block", "box", (0.1, 0.1, 0.1), (0.55, 0.0, 0.95)))
    arm = ArmModel(scene.compile(xml), JOINTS, TOOL, OPEN)
    free = ArmModel(PlanningScene().compile(xml), JOINTS, TOOL, OPEN)
    inside = solve_ik(free, np.array([0.55, 0.0, 0.95]), down(0.0), [HOME], IkSettings(),
                      np.random.default_rng(0))  # fmt: skip
    with pytest.raises(MotionPlanningError, match=r"goal configuration is invalid: .*block"):
        JointPlanner(arm, PlannerSettings(), 0.02).plan(HOME, inside)


def test_cartesian_line_is_straight(arm):
    rng = np.random.default_rng(3)
    planner = JointPlanner(arm, PlannerSettings.from_config(CONFIG["planning"]), 0.02)
    start = solve_ik(arm, np.array([0.6, 0.0, 0.95]), down(0.0), [HOME], IkSettings(), rng)
    line = cartesian_path(planner, start, np.array([0.6, 0.0, 0.85]), down(0.0), IkSettings(), rng)
    assert line.fraction == 1.0, line.reason
    for q in line.waypoints:
        position, _ = arm.forward(q)
        assert abs(position[0] - 0.6) < 0.003 and abs(position[1]) < 0.003
    assert arm.forward(line.waypoints[-1])[0][2] == pytest.approx(0.85, abs=0.002)


def test_cartesian_line_leaves_the_descent_to_the_arm_not_the_torso(arm):
    """With the joints' speeds a line favours the fast ones: a grasp's 10 cm descent (the
    tool 0.6 m ahead) keeps the torso (0.07 m/s) nearly still. Weighted by the square root of
    the speeds it moved 4.8 of the 10 cm, and the line took 1.67 s instead of 1.06 at the
    manipulation's limits."""
    rng = np.random.default_rng(3)
    planner = JointPlanner(arm, PlannerSettings.from_config(CONFIG["planning"]), 0.02)
    start = solve_ik(arm, np.array([0.6, 0.0, 0.95]), down(0.0), [HOME], IkSettings(), rng)
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    velocity, acceleration = config.timing_limits(arm)
    line = cartesian_path(
        planner, start, np.array([0.6, 0.0, 0.85]), down(0.0), IkSettings(), rng,
        speeds=velocity,
    )  # fmt: skip
    assert line.fraction == 1.0, line.reason
    torso = line.waypoints[:, JOINTS.index("torso_lift_joint")]
    assert np.ptp(torso) < 0.01, np.ptp(torso)
    timed = time_parameterize(line.waypoints, velocity, acceleration, stop_at_waypoints=False)
    assert timed.duration < 1.2, timed.duration


def test_a_dense_path_speeds_up_inside_a_segment_slow_at_both_ends():
    """A lift's last IK step moved the torso 7 mm in 1 cm of path, after a turn: a constant
    path acceleration within that segment crawled from the turn's speed to rest (4.5 s of a
    6.7 s lift). Cut into pieces it takes about the slow joint's own trapezoid."""
    v_max, a_max = np.array([0.07, 1.0]), np.array([0.1, 1.5])
    approach = np.column_stack([np.full(20, 0.25), np.linspace(0.0, 0.2, 20)])
    waypoints = np.vstack([approach, [0.257, 0.207]])  # the steep last step
    timed = time_parameterize(waypoints, v_max, a_max, 0.05, stop_at_waypoints=False)
    assert np.allclose(timed.positions[-1], waypoints[-1])
    torso_alone = 2 * math.sqrt(0.007 / 0.1)  # rest to rest over 7 mm at 0.1 m/s²
    arm_alone = 2 * math.sqrt(0.2 / 1.5)
    assert timed.duration < 1.5 * (torso_alone + arm_alone), timed.duration
    assert np.all(np.abs(timed.velocities) <= v_max * (1 + 1e-6))


def test_a_dense_path_ending_after_a_sharp_turn_does_not_crawl_to_rest():
    """A lift's last IK steps: one that moved almost the torso alone (a sharp turn: the path
    speed there 0.004 within the torso's acceleration), then a 2.6 cm step where it barely
    moved. Timed as one piece from that speed to rest the step took 14.6 s of a 16.7 s lift;
    cut into pieces the path speeds up inside it."""
    v_max, a_max = np.array([0.07, 1.4, 1.4]), np.array([0.1, 1.5, 1.5])
    line = np.column_stack([np.zeros(20), np.linspace(0.0, 0.2, 20), np.zeros(20)])
    turn = line[-1] + [0.0017, -0.0005, 0.0004]
    waypoints = np.vstack([line, turn, turn + np.array([0.00165, 0.0094, 0.024])])
    timed = time_parameterize(waypoints, v_max, a_max, 0.05, stop_at_waypoints=False)
    assert np.allclose(timed.positions[-1], waypoints[-1])
    assert np.all(np.abs(timed.velocities) <= v_max * (1 + 1e-6))
    assert timed.duration < 2.0, timed.duration  # 19.4 s as one piece


@pytest.mark.parametrize("stop", [True, False])
def test_time_parameterization_respects_limits_and_ends_at_rest(stop):
    rng = np.random.default_rng(4)
    waypoints = rng.uniform(-1, 1, size=(6, 3))
    if not stop:
        # A Cartesian line's IK points: dense and nearly collinear in joint space.
        waypoints = np.linspace(waypoints[0], waypoints[1], 40) + rng.normal(0, 1e-5, (40, 3))
    v_max, a_max = np.array([1.0, 0.5, 2.0]), np.array([2.0, 1.0, 3.0])
    timed = time_parameterize(waypoints, v_max, a_max, 0.01, stop_at_waypoints=stop)
    assert np.allclose(timed.positions[0], waypoints[0])
    assert np.allclose(timed.positions[-1], waypoints[-1])
    assert np.allclose(timed.velocities[[0, -1]], 0.0)
    assert np.all(np.diff(timed.times) > 0)
    assert np.all(np.abs(timed.velocities) <= v_max * (1 + 1e-6))
    acceleration = np.diff(timed.velocities, axis=0) / np.diff(timed.times)[:, None]
    assert np.all(np.abs(acceleration) <= a_max * 1.05 + 1e-6)
    if stop:  # every waypoint is passed exactly, at rest
        for point in waypoints:
            assert np.min(np.linalg.norm(timed.positions - point, axis=1)) < 1e-9
    with pytest.raises(ValueError):
        time_parameterize(np.array([[0.0, np.nan]]), v_max[:2], a_max[:2])


def test_a_dense_path_slows_only_where_a_slow_joint_moves():
    """A line where the slow joint (the torso's 0.07 m/s) moves only in its last tenth: the
    rest runs at the fast joints' speed, every limit kept (the old one-trapezoid timing ran
    the whole line at the steep stretch's pace)."""
    v_max, a_max = np.array([0.07, 1.0]), np.array([0.1, 1.5])
    fast = np.column_stack([np.zeros(90), np.linspace(0.0, 0.9, 90)])
    slow = np.column_stack([np.linspace(0.0, 0.05, 11)[1:], np.linspace(0.9, 1.0, 11)[1:]])
    waypoints = np.vstack([fast, slow])
    timed = time_parameterize(waypoints, v_max, a_max, 0.01, stop_at_waypoints=False)
    assert np.all(np.abs(timed.velocities) <= v_max * (1 + 1e-6))
    acceleration = np.diff(timed.velocities, axis=0) / np.diff(timed.times)[:, None]
    assert np.all(np.abs(acceleration) <= a_max * 1.05 + 1e-6)
    assert np.allclose(timed.positions[-1], waypoints[-1])
    steep = np.hypot(0.05, 0.1)  # the last tenth's length: its torso slope is 0.05 / steep
    at_the_slow_pace = (0.9 + steep) / (0.07 * steep / 0.05)
    assert timed.duration < 0.6 * at_the_slow_pace, (timed.duration, at_the_slow_pace)


def test_grasp_candidates_per_shape(catalog):
    fingers = FingerGeometry(tip=0.10, middle=0.045)
    settings = GraspSettings()
    centre = Pose(np.array([0.65, 0.0, 0.80]), np.eye(3))
    expected = {"red_cube": (4, 0), "green_triangle": (2, 0), "blue_hexagon": (6, 1)}
    for name, (tops, min_sides) in expected.items():
        spec = catalog.by_name(name)
        grasps = grasp_candidates(spec, centre, fingers, settings)
        top = [g for g in grasps if g.name.startswith("top")]
        side = [g for g in grasps if g.name.startswith("side")]
        assert len(top) == tops and len(side) >= min_sides
        for grasp in top:
            assert np.allclose(grasp.tool.rotation[:, 0], [0, 0, -1])  # approach down
            tip = grasp.tool.position[2] - fingers.tip
            assert tip == pytest.approx(centre.position[2] - spec.height / 2 + 0.015)
            assert grasp.pre_grasp.position[2] == pytest.approx(grasp.tool.position[2] + 0.10)
            # The closing axis lies across a pair of faces: its width fits the open gripper.
            assert 0.04 < grasp.width < 0.088
        # The object's pose in the tool frame recovers the object.
        recovered = grasps[0].tool.compose(grasps[0].object_in_tool)
        assert np.allclose(recovered.position, centre.position)
    # Places: the object upright on the table centre, just above its top.
    spec = catalog.by_name("red_cube")
    grasp = grasp_candidates(spec, centre, fingers, settings)[0]
    for above, release in place_candidates(spec, grasp.object_in_tool, np.array([0.7, 0.1]),
                                           0.69, settings)[:3]:  # fmt: skip
        placed = release.compose(grasp.object_in_tool)
        assert np.allclose(placed.position, [0.7, 0.1, 0.69 + 0.01 + 0.025])
        assert np.allclose(placed.rotation[:, 2], [0, 0, 1])
        assert above.position[2] == pytest.approx(release.position[2] + settings.place_height)


def test_scene_from_detections(catalog):
    detections = [
        Detection(3, Pose(np.array([0.66, 0.03, 0.80]), np.eye(3))),
        Detection(1, Pose(np.array([0.65, -0.55, 0.825]), np.eye(3))),
        Detection(4, Pose(np.array([0.66, -0.16, 0.875]), np.eye(3))),
        Detection(2, Pose(np.array([1.3, 0.2, 0.79125]), np.eye(3))),
    ]
    settings = SceneSettings(padding=0.01, table_thickness=0.06, table_margin=0.3)
    objects = {o.name: o for o in pick_scene(detections, catalog, settings)}
    assert objects["blue_hexagon"].shape == "cylinder"
    assert objects["blue_hexagon"].size == pytest.approx((0.035, 0.06))
    assert objects["gold_obstacle_4"].size == pytest.approx((0.06, 0.11))
    assert objects["red_cube"].shape == "box"
    assert objects["red_cube"].size == pytest.approx((0.035, 0.035, 0.035))
    assert objects["green_triangle"].size == pytest.approx((0.035, 0.0425, 0.02625))
    table = objects[PICK_TABLE]
    # the top at the bottoms, padded as every object
    assert table.position[2] + table.size[2] == pytest.approx(0.775 + settings.padding)
    for d in detections:
        below = d.pose.position.copy()
        below[2] = 0.76
        assert table.contains(below)
    with pytest.raises(SceneError):
        pick_scene([], catalog, settings)


def _surface(low, high, spacing=0.005) -> np.ndarray:
    """Points filling the box ``low``-``high`` (a sensor's points on a body, densely)."""
    axes = [np.arange(a, b + 1e-9, spacing) for a, b in zip(low, high, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def test_own_points_tell_an_arm_left_over_the_table_from_a_body_beside_it(arm):
    """After a preempted pick the arm may stand over the table, in the depth camera's view:
    the depth layer (test_table_occupancy) leaves what own_points marks to the robot."""
    settings = SceneSettings()
    q = solve_ik(arm, np.array([0.55, 0.25, 0.95]), down(0.0), [HOME], IkSettings(),
                 np.random.default_rng(0))  # fmt: skip
    arm.forward(q)
    # the gripper's geoms as a camera sees them: the corners of each one's box
    grip = [
        g
        for g in arm.own_geoms
        if np.linalg.norm(arm.data.geom_xpos[g] - [0.55, 0.25, 0.95]) < 0.12
    ]
    assert grip
    seen = []
    for geom in grip:
        centre, half = arm.model.geom_aabb[geom, :3], arm.model.geom_aabb[geom, 3:]
        corners = centre + half * np.array(list(itertools.product((-1, 1), repeat=3)))
        rotation = arm.data.geom_xmat[geom].reshape(3, 3)
        seen.append(arm.data.geom_xpos[geom] + corners @ rotation.T)
    missed = _surface((0.64, -0.2, 0.775), (0.70, -0.14, 0.895))  # a body beside the arm
    assert arm.own_points(q, np.vstack(seen), settings.depth_self_padding).all()
    assert not arm.own_points(q, missed, settings.depth_self_padding).any()


def test_delivery_table_found_in_a_noisy_arc():
    rng = np.random.default_rng(5)
    angles = np.linspace(math.pi * 0.65, math.pi * 1.35, 60)
    arc = np.column_stack([0.75 + 0.21 * np.cos(angles), 0.02 + 0.21 * np.sin(angles)])
    wall = np.column_stack([np.full(40, 3.0), np.linspace(-1, 1, 40)])
    points = np.vstack([arc + rng.normal(0, 0.005, arc.shape), wall])
    (circle,) = find_delivery_tables(points, 0.21, SceneSettings())
    assert math.hypot(circle.x - 0.75, circle.y - 0.02) < 0.01
    with pytest.raises(SceneError, match="no delivery table"):
        find_delivery_tables(wall, 0.21, SceneSettings())


def test_the_table_straight_ahead_is_chosen_over_a_nearer_neighbour_beside():
    """As Node A stood at the green table in a run: blue 0.71 m away on the left."""
    angles = np.linspace(0, math.tau, 90, endpoint=False)

    def seen_arc(cx, cy):  # the half facing the robot
        arc = np.column_stack([cx + 0.21 * np.cos(angles), cy + 0.21 * np.sin(angles)])
        return arc[np.hypot(*arc.T) < math.hypot(cx, cy)]

    beside, ahead = seen_arc(0.06, 0.71), seen_arc(0.75, 0.0)
    order = np.argsort(
        np.arctan2(np.vstack([ahead, beside])[:, 1], np.vstack([ahead, beside])[:, 0])
    )
    points = np.vstack([ahead, beside])[order]  # scan order: by bearing
    first, second = find_delivery_tables(points, 0.21, SceneSettings())
    assert math.hypot(first.x - 0.75, first.y) < 0.01
    assert math.hypot(second.x - 0.06, second.y - 0.71) < 0.01


def test_table_column_found_among_walls_and_round_tables():
    # The 4.2 cm column's face toward the laser, 0.98 m ahead.
    column = np.column_stack([np.full(4, 0.98 - 0.021), -0.27 + np.linspace(-0.021, 0.021, 4)])
    angles = np.linspace(math.pi * 0.7, math.pi * 1.3, 40)
    table = np.column_stack([1.2 + 0.21 * np.cos(angles), 0.6 + 0.21 * np.sin(angles)])
    wall = np.column_stack([np.full(60, 3.0), np.linspace(-2, 2, 60)])
    points = np.vstack([table, column, wall])
    centre = find_table_column(points, 0.042, SceneSettings())
    assert centre is not None and np.linalg.norm(centre - [0.98, -0.27]) < 0.01
    assert find_table_column(np.vstack([table, wall]), 0.042, SceneSettings()) is None
    # With the column the slab is a disc around it holding the whole top at any yaw.
    detections = [Detection(3, Pose(np.array([0.55, -0.3, 0.80]), np.eye(3)))]
    slab = {o.name: o for o in pick_scene(detections, load_catalog(), SceneSettings(), centre)}
    disc = slab[PICK_TABLE]
    assert disc.shape == "cylinder" and disc.size[0] >= 0.913 / math.sqrt(2)
    assert disc.position[2] + disc.size[1] == pytest.approx(0.775 + SceneSettings().padding)


def test_the_laser_fences_walls_and_cones_but_leaves_the_tables_to_their_shapes():
    wall = np.column_stack([np.linspace(0.0, 1.0, 101), np.full(101, 0.6)])  # 1 cm apart
    angles = np.linspace(math.pi * 0.6, math.pi * 1.4, 30)
    table = np.column_stack([0.75 + 0.21 * np.cos(angles), -0.3 + 0.21 * np.sin(angles)])
    far = np.array([[2.0, 0.0]])
    settings = SceneSettings()
    tables = [delivery_scene(Circle(0.75, -0.3, 0.21), 0.21, 0.69, settings.delivery_padding)]
    fence = laser_obstacles(np.vstack([table, wall, far]), settings, tables)
    centres = np.array([o.position for o in fence])
    assert np.allclose(centres[:, 1], 0.6)  # only the wall: the table's arc and the far point
    steps = np.diff(centres[:, 0])  # are left out; a column per 5 cm or so, each 5 cm in
    assert np.all(steps >= settings.laser_spacing - 1e-9)  # radius: they overlap, no gap
    assert np.all(steps < 2 * settings.laser_spacing) and centres[-1, 0] > 0.95
    assert all(o.shape == "cylinder" and o.size[0] == settings.laser_spacing for o in fence)
    assert all(o.position[2] - o.size[1] == pytest.approx(0.0) for o in fence)  # from the floor
    assert fence[0].size[1] * 2 == pytest.approx(settings.laser_height)


def test_the_cone_beside_the_west_pick_pose_is_in_the_scene():
    """blocked_pick, the cube picked from the west: going home, a planner's detour swung the
    gripper into the cone 0.98 m to the north-east, which the scene did not hold."""
    from sim_bridge.scenario import load_scenario
    from sim_bridge.simulation import Simulation
    from sim_bridge.world import build_world
    from test_support.direct_arm import DirectArm

    sim = Simulation(build_world(load_scenario("blocked_pick")), seed=0)
    _teleport(sim, 6.88, -2.66, 0.0)
    settings = SceneSettings.from_config(CONFIG["scene"])
    points = DirectArm(sim).scan_points()
    column = find_table_column(points, 0.042, settings)
    disc = table_disc(column, 0.775, 0.913, settings)
    fence = laser_obstacles(points, settings, [disc])
    cone = np.array([7.25 - 6.88, -1.75 + 2.66])  # cone_2 in base_footprint (yaw 0)
    gaps = [np.linalg.norm(np.array(o.position[:2]) - cone) - 0.183 for o in fence]
    assert min(gaps) < 0.02  # a column stands on the cone's face
    assert all(np.linalg.norm(np.array(o.position[:2]) - column) > disc.size[0] for o in fence)


# --- the sequence against the simulator ---------------------------------------------------------
@pytest.fixture
def simulation():
    from sim_bridge.scenario import load_scenario
    from sim_bridge.simulation import Simulation
    from sim_bridge.world import build_world

    world = build_world(load_scenario("default"))
    return Simulation(world, seed=0)


def _teleport(sim, x, y, yaw_deg):
    yaw = math.radians(yaw_deg)
    sim.set_model_pose("tiago", [x, y, 0.0], [math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])
    sim.step(300)


def _detections(sim) -> list[Detection]:
    """Ground truth in base_footprint (this test is about manipulation, not perception)."""

    def pose(name):
        p, q, _, _ = sim.model_pose(name)
        return Pose(p, Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix())

    base = pose("tiago").inverse()
    return [Detection(i, base.compose(pose(b))) for i, b in sim.world.object_bodies.items()]


def test_pick_and_place_the_cube_on_the_simulator(simulation, catalog, xml):
    from test_support.direct_arm import DirectArm

    sim = simulation
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    statuses, records, arm = [], [], DirectArm(sim)
    manipulator = ObjectsManipulator(
        xml, catalog, config, arm, statuses.append, on_held=records.append
    )
    with pytest.raises(ManipulationError, match="nothing is held"):
        manipulator.place()
    _teleport(sim, 7.55, -2.0, -90)
    with pytest.raises(ManipulationError, match="not among the detected"):
        manipulator.pick(3, [d for d in _detections(sim) if d.id != 3])
    others = {b: sim.model_pose(b)[0] for b in sim.world.object_bodies.values() if b != "red_cube"}
    resting = sim.model_pose("red_cube")[0]
    arm.move_gripper(config.gripper_closed, 1.0)  # as a place leaves it: it opens on the way
    gripper_moves, move_gripper = [], arm.move_gripper
    arm.move_gripper = lambda p, t, wait=True: (
        gripper_moves.append((p, t, wait)) or move_gripper(p, t, wait)
    )
    # The move to the safe pose starts before the rest is planned (it runs meanwhile).
    calls, plan, plan_by, execute = (
        [],
        manipulator.planner.plan,
        manipulator.planner.plan_by,
        arm.execute,
    )
    manipulator.planner.plan = lambda *a, **k: calls.append(("plan", a[3])) or plan(*a, **k)
    manipulator.planner.plan_by = lambda *a, **k: calls.append(("plan", a[4])) or plan_by(*a, **k)
    arm.execute = lambda j, t, wait=True: calls.append(("execute", wait)) or execute(j, t, wait)
    held = manipulator.pick(3, _detections(sim))
    assert calls[:3] == [
        ("plan", "moving to the safe pose"),
        ("execute", False),
        ("plan", calls[2][1]),
    ], calls
    assert calls[2][1].startswith("moving above red_cube")
    # Open (on the way) and close; the check after the lift only reads the fingers. Each move
    # takes its travel at the fingers' 0.05 m/s (the cube: 5 cm wide, opened to 4 cm); they
    # were 1-1.5 s each, and a second closing after the lift 1.7 s.
    assert [(p, w) for p, _, w in gripper_moves] == [
        (pytest.approx(0.04), False),
        (config.gripper_closed, True),
    ], gripper_moves
    assert [t for _, t, _ in gripper_moves] == pytest.approx([0.8, 0.8], abs=0.03)
    assert held.spec.name == "red_cube"
    assert sim.model_pose("red_cube")[0][2] > resting[2] + 0.03
    for body, position in others.items():
        assert np.linalg.norm(sim.model_pose(body)[0] - position) < 0.005, body
    assert {"approaching", "grasping", "lifting"} <= set(statuses)
    assert any(s.startswith("no depth frame (at (") and "no camera" in s for s in statuses)
    assert not [k for k in sim.contacts if k[1] != "red_cube"], sim.contacts
    # Node C restarted while carrying (the robot is the same): it goes on from the record.
    record = records[-1].as_dict()
    manipulator = ObjectsManipulator(xml, catalog, config, arm, on_held=records.append)
    assert "still holding red_cube" in manipulator.resume(Held.from_dict(record, catalog))
    assert manipulator.held.object_in_tool.position == pytest.approx(held.object_in_tool.position)
    _teleport(sim, 10.587, -1.1, 90)
    calls.clear()
    plan = manipulator.planner.plan
    manipulator.planner.plan = lambda *a, **k: calls.append(("plan", a[3])) or plan(*a, **k)
    manipulator.place()
    assert calls[:3] == [
        ("plan", "moving to the safe place pose"), ("execute", False),
        ("plan", "moving above the delivery table"),
    ], calls  # fmt: skip
    sim.step(500)
    position, quaternion, _, _ = sim.model_pose("red_cube")
    assert math.hypot(position[0] - 10.587, position[1] + 0.354) < 0.02
    assert abs(1 - 2 * (quaternion[1] ** 2 + quaternion[2] ** 2)) > math.cos(math.radians(3))
    assert manipulator.held is None and not sim.data.eq_active.any() and records[-1] is None
    assert gripper_moves[-1][::2] == (config.gripper_closed, False)  # closed on the way home
    fingers = arm.joint_positions(config.finger_joints)
    assert np.allclose(fingers, config.gripper_closed, atol=0.002), fingers


def _only_the_cube_moved(sim, resting: dict) -> None:
    """The cube lifted; every other body of ``resting`` (its positions) still, untouched."""
    assert sim.model_pose("red_cube")[0][2] > resting["red_cube"][2] + 0.03
    for body, position in resting.items():
        if body != "red_cube":
            assert np.linalg.norm(sim.model_pose(body)[0] - position) < 0.005, body
    assert not [k for k in sim.contacts if k[1] != "red_cube"], sim.contacts


def test_an_obstacle_whose_tag_was_missed_is_avoided_through_the_depth_camera(
    simulation, catalog, xml
):
    """A gold obstacle 3 cm before the cube, between the robot and it, not among the
    detections: without the depth layer this pick knocked it over (moved 0.97 m)."""
    from sim_bridge.sensors import CameraRenderer
    from sim_bridge.snapshot import place_robot
    from test_support.direct_arm import DirectArm

    sim = simulation
    hidden = "gold_obstacle_7"
    sim.set_model_pose(hidden, [7.52, -2.555, sim.model_pose(hidden)[0][2]], [1, 0, 0, 0])
    place_robot(sim.world, sim.data, 7.52, -2.0, -math.pi / 2, HEAD_DOWN)
    sim.step(300)
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    camera = CameraRenderer(sim.world.model)
    statuses = []
    manipulator = ObjectsManipulator(xml, catalog, config, DirectArm(sim, camera), statuses.append)
    resting = {b: sim.model_pose(b)[0] for b in sim.world.object_bodies.values()}
    detections = [d for d in _detections(sim) if sim.world.object_bodies[d.id] != hidden]
    try:
        manipulator.pick(3, detections)
    finally:
        camera.close()
    assert manipulator.figures.depth_cells > 0, statuses
    _only_the_cube_moved(sim, resting)


def test_an_obstacle_out_of_the_view_ahead_is_seen_from_the_arms_side(catalog, xml):
    """A randomized scene (seed 41): gold_obstacle_6 stands by the near edge on the robot's
    right, its tag and top out of the view ahead, where the arm swings over the table; with
    the depth frame ahead alone this pick pushed it 0.9 m."""
    from sim_bridge.scenario import load_room, load_scenario
    from sim_bridge.sensors import CameraRenderer
    from sim_bridge.simulation import Simulation
    from sim_bridge.snapshot import place_robot
    from sim_bridge.world import build_world
    from test_support.direct_arm import DirectArm
    from test_support.oracles import pick_approach

    world = build_world(load_scenario(seed=41))
    sim = Simulation(world, seed=41)
    sim.set_model_pose("blue_hexagon", [7.0, 0.0, 0.05], [1, 0, 0, 0])  # delivered first
    x, y, yaw = pick_approach(world.scenario, load_room(), 3)
    x, yaw = x + 0.015, yaw + math.radians(0.5)  # where Node A's approach stopped
    sim.set_model_pose("tiago", [x, y, 0.0], [math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])
    place_robot(world, sim.data, x, y, yaw, HEAD_DOWN)
    sim.step(300)
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    camera = CameraRenderer(world.model)
    manipulator = ObjectsManipulator(xml, catalog, config, DirectArm(sim, camera))
    resting = {b: sim.model_pose(b)[0] for b in world.object_bodies.values() if b != "blue_hexagon"}
    seen = ("red_cube", "green_triangle", "gold_obstacle_5")  # Node B's view ahead, there
    detections = [d for d in _detections(sim) if world.object_bodies[d.id] in seen]
    try:
        manipulator.pick(3, detections)
    finally:
        camera.close()
    _only_the_cube_moved(sim, resting)


def test_a_placed_object_that_rolls_off_is_a_failed_place(catalog, xml):
    """The check after a place: the cube leaves the table at its release (as a toppled
    object rolls off); the head's look at the place point finds nothing standing there, and
    the place fails with why, the gripper empty."""
    from sim_bridge.scenario import load_scenario
    from sim_bridge.sensors import CameraRenderer
    from sim_bridge.simulation import Simulation
    from sim_bridge.snapshot import place_robot
    from sim_bridge.world import build_world
    from test_support.direct_arm import DirectArm

    sim = Simulation(build_world(load_scenario("default")), seed=0)
    place_robot(sim.world, sim.data, 7.52, -2.0, -math.pi / 2, HEAD_DOWN)
    sim.step(300)
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    camera = CameraRenderer(sim.world.model)
    arm = DirectArm(sim, camera)
    statuses = []
    manipulator = ObjectsManipulator(xml, catalog, config, arm, statuses.append)
    detach = arm.detach

    def rolls_off(name):
        detach(name)
        sim.set_model_pose(name, [10.2, -1.6, 0.03], [1, 0, 0, 0])  # on the floor

    try:
        manipulator.pick(3, _detections(sim))
        _teleport(sim, 10.587, -1.1, 90)
        arm.detach = rolls_off
        with pytest.raises(ManipulationError, match="released red_cube on the table, but no body"):
            manipulator.place()
    finally:
        camera.close()
    assert manipulator.held is None and not sim.data.eq_active.any()
    assert not any(s.startswith("placed") for s in statuses), statuses


def test_a_restart_with_an_empty_gripper_releases_what_was_recorded(simulation, catalog, xml):
    from test_support.direct_arm import DirectArm

    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    records = []
    manipulator = ObjectsManipulator(
        xml, catalog, config, DirectArm(simulation), on_held=records.append
    )
    cube = catalog[3]
    finger = cube.dimensions["size"][0] / 2
    record = Held(cube, Pose(np.zeros(3), np.eye(3)), "top", finger).as_dict()
    assert "released" in manipulator.resume(Held.from_dict(record, catalog))
    assert manipulator.held is None and records == [None]
    assert not simulation.data.eq_active.any()


def test_a_grasp_that_closes_on_nothing_fails_and_leaves_nothing_attached(simulation, xml):
    from test_support.direct_arm import DirectArm

    sim = simulation
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    manipulator = ObjectsManipulator(xml, load_catalog(), config, DirectArm(sim))
    _teleport(sim, 7.55, -2.0, -90)
    # The cube reported 9 cm to the robot's right of where it is: the fingers close on air.
    detections = [
        Detection(d.id, d.pose.moved(np.array([0.0, -0.09, 0.0])) if d.id == 3 else d.pose)
        for d in _detections(sim)
    ]
    resting = sim.model_pose("red_cube")[0]
    with pytest.raises(ManipulationError, match="not between them"):
        manipulator.pick(3, detections)
    assert manipulator.held is None and not sim.data.eq_active.any()
    assert np.linalg.norm(sim.model_pose("red_cube")[0] - resting) < 0.01
    # The arm backed out the way it came: home again, out of the camera's view.
    assert np.abs(manipulator.runner.current() - config.home).max() < 0.05


def test_a_pick_that_fails_after_the_lift_puts_the_object_back_where_it_was(simulation, xml):
    """A CI run: the arm stalled on its way home with the cube; the gripper let go where the
    arm stopped and the cube fell to the floor. Now the arm carries it back down first."""
    from test_support.direct_arm import DirectArm, DirectArmError

    class StallingArm(DirectArm):
        """Fails the ``stall``-th trajectory (counted from 0), once."""

        def __init__(self, sim, stall: int) -> None:
            super().__init__(sim)
            self.stall, self.count = stall, 0

        def execute(self, joints, trajectory, wait=True) -> None:
            self.count += 1
            if self.count - 1 == self.stall:
                raise DirectArmError("arm_5_joint stalled")
            super().execute(joints, trajectory, wait)

    sim = simulation
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    statuses = []
    manipulator = ObjectsManipulator(
        xml, load_catalog(), config, StallingArm(sim, stall=4), statuses.append
    )
    _teleport(sim, 7.55, -2.0, -90)
    resting = sim.model_pose("red_cube")[0]
    with pytest.raises(ManipulationError, match="moving home: arm_5_joint stalled"):
        manipulator.pick(3, _detections(sim))
    sim.step(500)
    assert manipulator.held is None and not sim.data.eq_active.any()
    position, quaternion, _, _ = sim.model_pose("red_cube")
    assert np.linalg.norm(position - resting) < 0.01  # on the table where it stood, upright
    assert abs(1 - 2 * (quaternion[1] ** 2 + quaternion[2] ** 2)) > math.cos(math.radians(3))
    assert "backing out: lifting" in statuses
    assert np.abs(manipulator.runner.current() - config.home).max() < 0.05


@pytest.mark.parametrize(
    ("die_at", "fraction"), [(2, 0.5), (1, 0.6)], ids=["halfway-down-to-the-cube", "moving-above"]
)
def test_a_restarted_node_c_backs_an_arm_left_above_the_table_out_the_way_it_came(
    simulation, xml, die_at, fraction
):
    """Node C killed mid-pick leaves the arm among the objects, where the next detection would
    see it; the respawned one, given the route the dead one recorded, backs out along it (the
    route touched nothing on the way in) to home, touching nothing. A plan home could not: its
    scene does not know the objects yet (it knocked a gold obstacle over in 1 run of 3)."""
    from test_support.direct_arm import DirectArm
    from tiago_routine.operations.trajectory_timing import TimedTrajectory

    class Killed(BaseException):
        pass

    class DyingArm(DirectArm):
        """Runs the ``die_at``-th trajectory (from 0) for ``fraction`` of its time, then dies."""

        def execute(self, joints, trajectory, wait=True) -> None:
            if self.count == die_at:
                cut = max(2, int(len(trajectory.times) * fraction))
                velocities = trajectory.velocities[:cut].copy()
                velocities[-1] = 0.0
                part = TimedTrajectory(
                    trajectory.times[:cut], trajectory.positions[:cut], velocities
                )
                super().execute(joints, part)
                raise Killed
            self.count += 1
            super().execute(joints, trajectory, wait)

    sim = simulation
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    catalog = load_catalog()
    _teleport(sim, 7.55, -2.0, -90)
    resting = {b: sim.model_pose(b)[0] for b in sim.world.object_bodies.values()}
    recorded: list = []
    dying = DyingArm(sim)
    dying.count = 0
    dead = ObjectsManipulator(xml, catalog, config, dying, on_route=recorded.append)
    with pytest.raises(Killed):
        dead.pick(3, _detections(sim))
    route = [Motion.from_dict(m.as_dict()) for m in recorded[-1]]  # as the parameter keeps it
    assert len(route) == die_at + 1
    statuses = []
    restarted = ObjectsManipulator(xml, catalog, config, DirectArm(sim), statuses.append)
    assert np.abs(restarted.runner.current() - config.home).max() > 0.5
    restarted.route = route
    assert "backed out the way it came" in restarted.tuck()
    assert np.abs(restarted.runner.current() - config.home).max() < 0.05
    assert restarted.route == [] and restarted.tuck() == "the arm is home"
    assert not any("tucking" in s for s in statuses), statuses  # no plan: the route
    for body, position in resting.items():
        assert np.linalg.norm(sim.model_pose(body)[0] - position) < 0.002, body
    assert not sim.contacts, sim.contacts


def test_a_restarted_node_c_off_its_recorded_route_plans_the_arm_home(simulation, xml):
    """With no route that passes where the arm is (a stale record), the tuck plans home."""
    from test_support.direct_arm import DirectArm

    sim = simulation
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    _teleport(sim, 9.0, -1.0, 180)  # the big room, nothing within the arm's reach
    manipulator = ObjectsManipulator(xml, load_catalog(), config, DirectArm(sim))
    out = config.home + np.array([0.1, 0.6, 0.5, 0.0, -0.6, 0.0, 0.0, 0.0])
    manipulator.runner.run(Motion("out", np.array([config.home, out])), record=False)
    stale = Motion("elsewhere", np.array([config.home, config.home - 0.4]))
    manipulator.route = [stale]
    assert "tucked" in manipulator.tuck()
    assert np.abs(manipulator.runner.current() - config.home).max() < 0.05
    assert manipulator.route == []
    assert not sim.contacts, sim.contacts


def test_the_moves_to_the_safe_poses_and_home_run_within_the_transit_limits(simulation, xml):
    """Away from anything, with nothing precise after them, they are timed faster; a route
    recorded as a parameter keeps the flag."""
    from test_support.direct_arm import DirectArm

    sim = simulation
    config = ManipulationConfig.from_config(
        CONFIG, yaml.safe_load(config_file("room.yaml").read_text())
    )
    _teleport(sim, 9.0, -1.0, 180)  # the big room, nothing within the arm's reach
    manipulator = ObjectsManipulator(xml, load_catalog(), config, DirectArm(sim))
    out = config.home + np.array([0.0, 0.6, 0.5, 0.0, -0.6, 0.0, 0.0, 0.0])  # the arm alone
    durations = {}
    for transit in (False, True):
        manipulator.figures = Figures()
        for path in ([config.home, out], [out, config.home]):
            manipulator.runner.run(Motion("m", np.array(path), transit=transit), record=False)
        durations[transit] = manipulator.figures.arm_time
        assert np.abs(manipulator.runner.current() - config.home).max() < 0.05
    assert durations[True] < 0.85 * durations[False], durations
    assert not sim.contacts, sim.contacts
    motion = Motion("m", np.array([config.home, out]), transit=True)
    assert Motion.from_dict(motion.as_dict()).transit and motion.reversed().transit


def test_the_way_back_reverses_the_route_from_where_the_arm_is():
    a, b, c = np.zeros(2), np.array([1.0, 0.0]), np.array([1.0, 1.0])
    route = [Motion("out", np.array([a, b])), Motion("up", np.array([b, (b + c) / 2, c]))]
    # Between the line's first two points: back to the first, then along "out" reversed.
    steps = way_back(route, np.array([1.01, 0.3]), 0.05)
    assert [s.status for s in steps] == ["backing out: up", "backing out: out"]
    np.testing.assert_allclose(steps[0].waypoints, [[1.01, 0.3], (b + c) / 2, b])
    np.testing.assert_allclose(steps[1].waypoints, [b, a])
    # Halfway along "out": only that motion, from there.
    steps = way_back(route, np.array([0.4, 0.0]), 0.05)
    assert len(steps) == 1
    np.testing.assert_allclose(steps[0].waypoints, [[0.4, 0.0], a])
    assert way_back(route, np.array([0.4, 0.2]), 0.05) is None  # off the route: stale
    assert way_back([], a, 0.05) is None
    assert distance_to_path(route[1].waypoints, np.array([1.3, 0.5])) == pytest.approx(0.3)
