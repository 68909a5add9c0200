"""Navigation's pure cores without ROS: the map, the costmap, the global planner, the local
controller's rules, circle fitting, obstacle extraction and scan matching."""

import itertools
import math
import time

import numpy as np
import pytest

from tiago_routine.models.occupancy_grid import OCCUPIED, OccupancyGrid, load_map
from tiago_routine.operations.costmap import INSCRIBED, Costmap, CostmapSettings
from tiago_routine.operations.global_planner import (
    GoalInCollisionError,
    PlanningError,
    densify,
    path_cost,
    plan,
    route_costs,
    worth_switching,
)
from tiago_routine.operations.local_planner import (
    ALIGN_BRAKING_SHARE,
    BRAKING_SHARE,
    LocalPlanner,
    LocalPlannerSettings,
    escape_motion,
    recovery_kind,
)
from tiago_routine.operations.obstacles_detector import (
    ObstaclesSettings,
    circles_in_scan,
    clusters,
    merge,
)
from tiago_routine.operations.scan_matcher import ScanMatcher
from tiago_routine.util.circle import fit_circle
from tiago_routine.util.navigation_config import load_navigation_config


@pytest.fixture(scope="module")
def room_map():
    return load_map()


def small_grid(walls):
    """A 4 x 3 m free grid at 5 cm with the given occupied rectangles (x0, y0, x1, y1)."""
    grid = OccupancyGrid(np.zeros((60, 80), np.int8), 0.05, (0.0, 0.0))
    rows, cols = np.mgrid[0:60, 0:80]
    xs, ys = grid.to_world(rows, cols)
    for x0, y0, x1, y1 in walls:
        grid.data[(xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1)] = OCCUPIED
    return grid


def test_the_map_holds_the_walls_and_frees_the_rooms(room_map):
    row, col = room_map.to_cell(-0.80, 0.0)  # start room west wall
    assert room_map.data[row, col] == OCCUPIED
    for x, y in ((0.0, 0.0), (3.0, 0.0), (7.825, -2.983), (11.5, -2.0)):
        row, col = room_map.to_cell(x, y)
        assert room_map.data[row, col] == 0, (x, y)  # furniture is not in the map
    assert room_map.resolution == 0.05


def test_inflation_makes_the_wall_neighbourhood_lethal():
    costmap = Costmap(small_grid([(1.9, 0.0, 2.1, 3.0)]))
    assert not costmap.footprint_free(np.array([2.2]), np.array([1.5]))[0]
    assert costmap.footprint_free(np.array([2.5]), np.array([1.5]))[0]
    cost = costmap.cost()
    r, c = costmap.grid.to_cell(2.6, 1.5)
    r2, c2 = costmap.grid.to_cell(3.5, 1.5)
    assert cost[r, c] > cost[r2, c2] >= 0.0


def test_the_published_costmap_has_costmap_2d_values_and_a_local_window():
    costmap = Costmap(small_grid([(1.9, 0.0, 2.1, 3.0)]))
    grid = costmap.occupancy()
    at = {x: grid.data[costmap.grid.to_cell(x, 1.5)] for x in (2.0, 2.3, 2.6, 3.9)}
    assert at[2.0] == OCCUPIED  # the wall
    assert at[2.3] == INSCRIBED  # the robot's centre may not be there
    assert 0 < at[2.6] < INSCRIBED  # the decaying cost
    assert at[3.9] == 0
    local = costmap.occupancy((3.0, 1.5), 0.5)
    assert local.data.shape == (21, 21)
    assert local.origin == pytest.approx((2.5, 1.0))
    assert local.data[10, 10] == grid.data[costmap.grid.to_cell(3.0, 1.5)]
    clipped = costmap.occupancy((0.1, 0.1), 0.5)  # at the grid's corner
    assert clipped.data.shape == (13, 13) and clipped.origin == (0.0, 0.0)


def test_laser_marks_hits_and_clears_what_it_sees_through():
    costmap = Costmap(small_grid([]))
    costmap.mark_laser((0.5, 1.5), np.array([[2.0, 1.5]]))
    assert costmap.laser[costmap.grid.to_cell(2.0, 1.5)]
    costmap.mark_laser((0.5, 1.5), np.array([[3.5, 1.5]]))  # the obstacle has gone
    assert not costmap.laser[costmap.grid.to_cell(2.0, 1.5)]
    assert costmap.laser[costmap.grid.to_cell(3.5, 1.5)]


def test_the_plan_goes_through_the_gap():
    # A wall across the grid with a 1 m gap at y 2.0 ... 3.0.
    costmap = Costmap(small_grid([(1.9, 0.0, 2.1, 2.0)]))
    path = plan(costmap, (0.5, 0.5), (3.5, 0.5))
    assert path[0].tolist() == [0.5, 0.5] and path[-1].tolist() == [3.5, 0.5]
    dense = densify(path, 0.02)
    assert costmap.footprint_free(dense[:, 0], dense[:, 1]).all()
    assert dense[:, 1].max() > 2.2  # through the gap


def test_no_path_and_bad_goals_are_refused_with_the_reason():
    costmap = Costmap(small_grid([(1.9, 0.0, 2.1, 3.0)]))
    with pytest.raises(PlanningError, match="no path"):
        plan(costmap, (0.5, 0.5), (3.5, 0.5))
    with pytest.raises(PlanningError, match="inside a wall"):
        plan(costmap, (0.5, 0.5), (2.0, 1.0))
    with pytest.raises(PlanningError, match="outside the map"):
        plan(costmap, (0.5, 0.5), (9.0, 0.5))
    with pytest.raises(PlanningError, match="in collision"):
        plan(costmap, (0.5, 0.5), (2.2, 1.0))


def test_a_recovery_moves_away_from_the_obstacle_beside_the_robot_turning_the_least():
    """A table south of the robot: the way out is north, whichever way the robot faces (it
    backs out when its back points there). Straight back drove it into the table."""
    costmap = Costmap(small_grid([(1.8, 0.5, 2.2, 0.9)]))  # a block, its top face at y 0.9
    clearance = costmap.local_clearance(2.0, 1.25)
    turn, drive = escape_motion((2.0, 1.25, math.radians(60)), clearance, 0.25)
    assert drive > 0 and 60 + math.degrees(turn) == pytest.approx(90, abs=15)
    turn, drive = escape_motion((2.0, 1.25, math.radians(-80)), clearance, 0.25)  # facing it
    assert drive < 0 and abs(math.degrees(turn)) < 15
    after = 1.25 + abs(drive)  # north, either way
    assert (
        clearance(np.array([2.0]), np.array([after]))[0]
        > clearance(np.array([2.0]), np.array([1.25]))[0]
    )
    assert escape_motion((2.0, 1.5, 0.0), lambda xs, ys: np.full(np.shape(xs), 2.0), 0.25) is None


def test_recoveries_replan_then_look_round_then_move_away_but_blocked_skip_the_look():
    assert [recovery_kind(a, blocked=False) for a in (1, 2, 3, 4)] == [
        "replan", "rotate", "move away", "move away",
    ]  # fmt: skip
    assert [recovery_kind(a, blocked=True) for a in (1, 2, 3)] == [
        "replan", "move away", "move away",
    ]  # fmt: skip


def test_a_replan_keeps_the_way_round_unless_blocked_or_clearly_cheaper():
    """A divider with a gap at each end: the two ways round cost the same, so a replan keeps
    the one being followed (the robot swung between them round the real divider)."""
    costmap = Costmap(small_grid([(1.9, 0.9, 2.1, 2.1)]))
    start, goal = (0.5, 1.5), (3.5, 1.5)
    one_way = plan(costmap, start, goal)
    other_way = np.column_stack([one_way[:, 0], 3.0 - one_way[:, 1]])  # mirrored
    assert np.isfinite(path_cost(costmap, one_way))
    assert path_cost(costmap, other_way) == pytest.approx(path_cost(costmap, one_way), rel=0.05)
    assert not worth_switching(costmap, one_way, other_way, 4.0, 0.15)
    assert not worth_switching(costmap, other_way, one_way, 4.0, 0.15)
    detour = np.array([start, (0.5, 2.55), (3.5, 2.55), goal])
    assert worth_switching(costmap, detour, one_way, 4.0, 0.15)  # much longer: switch
    middle = densify(other_way, 0.05)[len(densify(other_way, 0.05)) // 2]
    costmap.mark_laser(start, np.array([middle]))  # something now stands on the other way
    costmap.update()
    assert path_cost(costmap, other_way) == math.inf
    assert worth_switching(costmap, other_way, plan(costmap, start, goal), 4.0, 0.15)
    assert path_cost(costmap, np.array([start, (9.0, 1.5)])) == math.inf  # off the map


def test_plans_on_the_room_map_from_the_start_to_the_pick_and_delivery_halves(room_map):
    costmap = Costmap(room_map)
    for goal in ((8.1, -2.0), (7.72, -4.0), (11.587, 0.35), (11.3, -2.5)):
        start = time.perf_counter()
        path = plan(costmap, (0.0, 0.0), goal)
        elapsed = time.perf_counter() - start
        assert elapsed < 1.0, f"planning took {elapsed:.2f} s"
        dense = densify(path, 0.02)
        assert costmap.footprint_free(dense[:, 0], dense[:, 1]).all(), goal


def corridor_costmap() -> Costmap:
    """Walls along y = 0.3 and y = 1.37: 1.07 m wide, as the corridor (its centre y 0.835)."""
    walls = [(0.0, 0.0, 4.0, 0.3), (0.0, 1.37, 4.0, 3.0)]
    return Costmap(small_grid(walls), CostmapSettings.from_config(load_navigation_config()))


def follow(planner, costmap, start, steps=2000, dt=0.05, track=None):
    """Integrate the unicycle under the planner's commands; the final pose and the states
    (``track`` collects every pose)."""
    x, y, yaw = start
    states = []
    for _ in range(steps):
        command = planner.command((x, y, yaw), costmap.clearance, dt)
        states.append(command.state)
        if command.state in ("arrived", "blocked"):
            break
        x += command.linear * math.cos(yaw) * dt
        y += command.linear * math.sin(yaw) * dt
        yaw += command.angular * dt
        if track is not None:
            track.append((x, y))
    return (x, y, yaw), states


def test_route_costs_go_round_walls_and_discs_in_one_search():
    """The costs ``plan`` minimizes, for many points at once: round the wall's end (not the
    straight-line distance), inf where no way leads, and round a disc marked on the map."""
    costmap = Costmap(small_grid([(1.9, 0.0, 2.1, 2.0)]))  # a wall with a gap north of it
    near, beyond, walled = (1.0, 0.5), (3.0, 0.5), (2.0, 1.0)
    costs = route_costs(costmap, (0.5, 0.5), [near, beyond, walled, (9.0, 9.0)])
    assert costs[0] == pytest.approx(0.5, abs=0.1)
    assert costs[1] > 2 * 2.5  # up through the gap and down again: > 2 x the straight 2.5 m
    assert path_cost(costmap, plan(costmap, (0.5, 0.5), beyond)) == pytest.approx(
        costs[1], rel=0.15
    )  # the plan's shortcut path costs about the same
    assert costs[2:] == [math.inf, math.inf]  # inside the wall, outside the map
    open_costmap = Costmap(small_grid([]))
    open_costmap.mark_discs([(2.0, 1.5, 0.4)])
    open_costmap.update()
    assert open_costmap.clearance(np.array([2.0]), np.array([1.5]))[0] == 0.0
    straight = route_costs(Costmap(small_grid([])), (0.5, 1.5), [(3.5, 1.5)])[0]
    assert route_costs(open_costmap, (0.5, 1.5), [(3.5, 1.5)])[0] > straight + 0.3


def test_the_controller_reaches_the_goal_within_tolerance():
    costmap = Costmap(small_grid([(1.9, 0.0, 2.1, 2.0)]))
    planner = LocalPlanner()
    planner.set_plan(plan(costmap, (0.5, 0.5), (3.5, 0.8)), math.pi / 2)
    (x, y, yaw), states = follow(planner, costmap, (0.5, 0.5, 0.0))
    assert states[-1] == "arrived"
    assert math.hypot(x - 3.5, y - 0.8) <= 0.05
    assert abs(math.remainder(yaw - math.pi / 2, math.tau)) <= math.radians(3)


def test_the_fine_approach_slows_in_proportion_to_the_distance_left():
    """The last 0.4 m at fine_approach_gain per metre: quicker with a higher gain, and the
    stop is as precise (the speed at the tolerance is min_linear either way)."""
    config = load_navigation_config()
    costmap = Costmap(small_grid([]))
    durations = {}
    for gain in (1.0, float(config["local_planner"]["fine_approach_gain"])):
        settings = LocalPlannerSettings.from_config(config)
        settings.fine_approach_gain = gain
        planner = LocalPlanner(settings)
        planner.set_plan(np.array([[0.5, 1.5], [0.9, 1.5]]), 0.0)
        (x, y, _), states = follow(planner, costmap, (0.5, 1.5, 0.0))
        assert states[-1] == "arrived"
        assert math.hypot(x - 0.9, y - 1.5) <= 2 * settings.xy_tolerance
        durations[gain] = 0.05 * len(states)
    slow, fast = durations.values()
    assert fast < 0.7 * slow, durations


def test_the_approach_brakes_within_the_bases_deceleration():
    """The speed allowed at each distance from the goal is one the base can brake from
    (BRAKING_SHARE of its acceleration): v = 2 d alone asked 1.6 m/s² at the fine
    approach's edge; and the approach from full speed is never commanded faster."""
    settings = LocalPlannerSettings.from_config(load_navigation_config())
    planner = LocalPlanner(settings)
    d = np.linspace(0.0, 1.0, 2001)
    v = np.array([planner.braking_speed(x) for x in d])
    deceleration = np.diff(v**2) / (2 * np.diff(d))  # v dv/dd
    assert deceleration.max() <= BRAKING_SHARE * settings.linear_acceleration + 1e-6
    assert v[d >= 0.8].min() >= settings.max_linear  # the last 0.8 m only (1 m/s: 0.63 m)
    costmap = Costmap(small_grid([]))
    planner.set_plan(np.array([[0.3, 1.5], [3.3, 1.5]]), 0.0)
    planner.reset_velocity((settings.max_linear, 0.0))
    x = 1.0
    for _ in range(400):
        command = planner.command((x, 1.5, 0.0), costmap.clearance, 0.05)
        if command.state == "arrived":
            break
        assert command.linear <= planner.braking_speed(3.3 - x) + 1e-9
        x += command.linear * 0.05
    assert command.state == "arrived" and 3.3 - x < settings.xy_tolerance


def test_a_goal_just_passed_is_backed_up_to_not_turned_round_to():
    """4 cm past the goal (the base braked late): backing up straight, no turn (turning
    round to drive 4 cm and back took 7 s); further past, it turns as before."""
    settings = LocalPlannerSettings.from_config(load_navigation_config())
    costmap = Costmap(small_grid([]))
    planner = LocalPlanner(settings)
    planner.set_plan(np.array([[0.5, 1.5], [1.0, 1.5]]), 0.0)
    (x, _, yaw), states = follow(planner, costmap, (1.04, 1.5, 0.0))
    assert states[0] == "reversing" and "turning" not in states, states
    assert states[-1] == "arrived"
    assert abs(x - 1.0) <= settings.xy_tolerance and abs(yaw) < math.radians(2)
    planner.set_plan(np.array([[0.5, 1.5], [1.0, 1.5]]), 0.0)
    assert planner.command((1.3, 1.5, 0.0), costmap.clearance, 0.05).state == "turning"


def test_near_the_goal_the_base_steers_in_rather_than_turning_to_face_it():
    """7 cm from the goal and 40 deg off the heading (the plan's last bend): it arcs in and
    then turns to the goal's yaw; turning to face the goal first, then to the yaw, took 5 s.
    Further out the fine approach still turns to face the goal first."""
    settings = LocalPlannerSettings.from_config(load_navigation_config())
    costmap = Costmap(small_grid([]))
    planner = LocalPlanner(settings)
    goal = (1.0 + 0.07 * math.cos(math.radians(40)), 1.5 + 0.07 * math.sin(math.radians(40)))
    planner.set_plan(np.array([[0.5, 1.5], goal]), math.radians(90))
    (x, y, _), states = follow(planner, costmap, (1.0, 1.5, 0.0))
    assert states[0] == "approaching" and "turning" not in states, states
    assert states[-1] == "arrived"
    assert math.hypot(x - goal[0], y - goal[1]) <= settings.xy_tolerance
    planner.set_plan(np.array([[0.5, 1.5], [1.2, 1.7]]), 0.0)
    assert planner.command((1.0, 1.5, 0.0), costmap.clearance, 0.05).state == "turning"


def test_a_command_at_the_same_instant_does_not_ramp():
    """move_base passes the sim time since its last command: a loop catching up runs several
    times at one instant, and ramping a nominal period each, the commands ran ahead of the
    base (0.02 m/s asked, 0.32 driven, a goal passed by 6 cm and turned round to)."""
    settings = LocalPlannerSettings.from_config(load_navigation_config())
    costmap = Costmap(small_grid([]))
    planner = LocalPlanner(settings)
    planner.set_plan(np.array([[0.5, 1.5], [0.9, 1.5]]), 0.0)
    planner.reset_velocity((settings.max_linear, 0.0))
    pose = (0.7, 1.5, 0.0)  # in the fine approach: it wants to brake
    assert planner.command(pose, costmap.clearance, 0.0).linear == settings.max_linear
    assert planner.command(pose, costmap.clearance, 0.05).linear == pytest.approx(
        settings.max_linear - 0.05 * settings.linear_acceleration
    )


def test_a_plan_that_replaces_another_ramps_from_the_speed_driven_at():
    """move_base hands a replaced goal's last command to the next one: on a straight way the
    first command keeps the speed (a fresh ramp from standing would brake the base to one
    acceleration step)."""
    settings = LocalPlannerSettings.from_config(load_navigation_config())
    costmap = Costmap(small_grid([]))
    planner = LocalPlanner(settings)
    planner.set_plan(np.array([[0.5, 1.5], [3.5, 1.5]]), 0.0)
    pose, speed = (1.0, 1.5, 0.0), 0.5
    planner.reset_velocity((speed, 0.0))
    first = planner.command(pose, costmap.clearance, 0.05)
    assert first.state == "following"
    assert first.linear >= speed
    assert planner.velocity == (first.linear, first.angular)
    standing = LocalPlanner(settings)
    standing.set_plan(np.array([[0.5, 1.5], [3.5, 1.5]]), 0.0)
    assert standing.command(pose, costmap.clearance, 0.05).linear <= (
        settings.linear_acceleration * 0.05 + 1e-9
    )


def test_the_turn_to_the_goals_yaw_brakes_as_late_as_the_acceleration_share_allows():
    """A quarter turn on the spot: near the time-optimal turn at the base's limits (accelerate,
    cruise, brake at ALIGN_BRAKING_SHARE of the acceleration), not a proportional law's long
    tail; it ends within the yaw tolerance and never turns faster than the limit."""
    settings = LocalPlannerSettings.from_config(load_navigation_config())
    planner = LocalPlanner(settings)
    planner.set_plan(np.array([[0.5, 1.5], [0.5, 1.5]]), math.pi / 2)
    costmap = Costmap(small_grid([]))
    (_, _, yaw), states = follow(planner, costmap, (0.5, 1.5, 0.0))
    assert states[-1] == "arrived"
    assert abs(math.remainder(yaw - math.pi / 2, math.tau)) <= settings.yaw_tolerance + 0.01
    w, a = settings.max_angular, settings.angular_acceleration
    braking = ALIGN_BRAKING_SHARE * a
    optimal = w / a + w / braking + (math.pi / 2 - w**2 / (2 * a) - w**2 / (2 * braking)) / w
    assert 0.05 * len(states) < optimal + 0.1, (0.05 * len(states), optimal)  # proportional: +0.33


def test_beside_the_maps_walls_the_base_keeps_its_speed_but_slows_for_what_was_sensed():
    """Down the corridor (0.26 m beyond the footprint each side) the clearance law held the
    base to 0.52 m/s: walls of the map are known before they are seen and the plan keeps off
    them, so only a mark the map lacks (a table, a person), at the same distance, slows it,
    or a corner of the plan ahead (the base cut the divider's end at speed and was blocked)."""
    settings = LocalPlannerSettings.from_config(load_navigation_config())
    costmap = corridor_costmap()
    costmap.mark_laser((1.0, 0.835), np.array([[1.5, 0.3], [2.0, 1.37]]))  # hits on the walls
    costmap.update()

    def speed(unmapped: float | None, plan=((0.5, 0.835), (3.8, 0.835))) -> float:
        planner = LocalPlanner(settings)
        planner.set_plan(np.array(plan), 0.0)
        planner.reset_velocity((settings.max_linear, 0.0))
        for _ in range(40):  # past the ramp from full speed
            command = planner.command((1.0, 0.835, 0.0), costmap.clearance, 0.05, unmapped)
        return command.linear

    assert costmap.unmapped_clearance(1.0, 0.835) == pytest.approx(2.0)  # nothing but walls
    assert speed(costmap.unmapped_clearance(1.0, 0.835)) == pytest.approx(settings.max_linear)
    assert speed(None) < 0.6 * settings.max_linear  # every obstacle as sensed: the old law
    # A corner 0.6 m ahead (the divider's end): beside a wall the base slows as before.
    corner = ((0.5, 0.835), (1.6, 0.835), (1.6, 1.2))
    assert speed(costmap.unmapped_clearance(1.0, 0.835), corner) == pytest.approx(speed(None))
    costmap.mark_laser((1.0, 0.835), np.array([[1.3, 0.835 + 0.535]]))  # a box on the wall
    assert costmap.unmapped_clearance(1.0, 0.835) == pytest.approx(2.0)  # the wall's own
    costmap.mark_laser((1.0, 0.835), np.array([[1.0, 0.45]]))  # 0.15 m off the wall
    assert costmap.unmapped_clearance(1.0, 0.835) == pytest.approx(0.385, abs=0.05)  # cells
    assert speed(costmap.unmapped_clearance(1.0, 0.835)) < 0.5 * settings.max_linear


def test_down_a_corridor_at_speed_the_base_converges_onto_the_plan_not_weaving():
    """Beside the map's walls on a straight plan the look-ahead keeps its length: shrunk to
    0.25 m there at 1 m/s, the base started 6 cm off the plan swung to 0.2 m the other side
    and was blocked at the wall (navigation_seed3's corridor; here with the commands taking
    effect 0.1 s late, as the control loop's latency)."""
    settings = LocalPlannerSettings.from_config(load_navigation_config())
    costmap = corridor_costmap()
    costmap.update()
    planner = LocalPlanner(settings)
    planner.set_plan(np.array([(0.3, 0.835), (3.9, 0.835)]), 0.0)
    planner.reset_velocity((settings.max_linear, 0.0))
    x, y, yaw, dt = 0.5, 0.835 + 0.06, 0.15, 0.05
    pending = [(settings.max_linear, 0.0)] * 2
    offsets, speeds = [], []
    while x < 3.3:
        command = planner.command(
            (x, y, yaw), costmap.clearance, dt, costmap.unmapped_clearance(x, y)
        )
        assert command.state == "following"
        pending.append((command.linear, command.angular))
        v, w = pending.pop(0)
        x, y, yaw = x + v * math.cos(yaw) * dt, y + v * math.sin(yaw) * dt, yaw + w * dt
        offsets.append(y - 0.835)
        speeds.append(v)
    assert max(abs(o) for o in offsets) < 0.15  # the first swing only
    assert max(abs(o) for o in offsets[-10:]) < 0.01  # on the plan
    assert max(speeds) > 0.9 * settings.max_linear


def test_the_controller_keeps_its_distance_round_a_corner():
    """Round a table-like block the robot stays at least 5 cm beyond its footprint (the
    tucked arm stands out to 0.28 m at the table's height)."""
    settings = CostmapSettings.from_config(load_navigation_config())
    costmap = Costmap(small_grid([(1.5, 0.9, 2.4, 1.8)]), settings)
    planner = LocalPlanner(LocalPlannerSettings.from_config(load_navigation_config()))
    planner.set_plan(plan(costmap, (0.6, 1.35), (2.0, 2.45)), 0.0)
    track = []
    _, states = follow(planner, costmap, (0.6, 1.35, math.pi / 2), track=track)
    assert states[-1] == "arrived"
    points = np.array(track)
    nearest = costmap.clearance(points[:, 0], points[:, 1]).min()
    assert nearest >= settings.robot_radius + 0.05, f"{nearest:.3f} m"


def test_the_controller_stops_for_an_obstacle_ahead_but_not_behind():
    costmap = Costmap(small_grid([]))
    planner = LocalPlanner()
    planner.set_plan(np.array([[0.5, 1.5], [3.5, 1.5]]), 0.0)
    costmap.mark_camera(np.array([[1.05, 1.5]]))  # 0.55 m ahead: inside radius + margin soon
    costmap.update()
    _, states = follow(planner, costmap, (0.5, 1.5, 0.0), steps=100)
    assert states[-1] == "blocked"
    costmap.clear_obstacles()
    costmap.mark_camera(np.array([[0.05, 1.5]]))  # 0.45 m behind
    costmap.update()
    planner.set_plan(np.array([[0.5, 1.5], [3.5, 1.5]]), 0.0)
    planner.reset_velocity()
    command = planner.command((0.5, 1.5, 0.0), costmap.clearance, 0.05)
    assert command.state == "following" and command.linear > 0


@pytest.mark.parametrize("seed", range(5))
def test_circle_fit_on_a_noisy_partial_arc(seed):
    rng = np.random.default_rng(seed)
    centre, radius = np.array([2.0, -1.0]), 0.183
    angles = rng.uniform(-0.8, 0.8, 30) + math.pi  # the arc a laser to the west would see
    points = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])
    points += rng.normal(0.0, 0.005, points.shape)
    circle = fit_circle(points)
    assert math.hypot(circle.x - centre[0], circle.y - centre[1]) < 0.02
    assert abs(circle.radius - radius) < 0.02


def test_clusters_are_the_runs_of_kept_points_within_the_gap():
    points = np.array(
        [[0.0, 0], [0.05, 0], [0.1, 0], [0.5, 0], [0.55, 0], [np.nan, 0], [0.6, 0], [0.65, 0],
         [0.7, 0], [0.75, 0]]
    )  # fmt: skip
    keep = np.ones(len(points), bool)
    keep[8] = False  # a point left out ends a run, as a gap or a NaN does
    runs = clusters(points, 0.1, keep)
    assert [len(r) for r in runs] == [3, 2, 2, 1]
    assert runs[2].tolist() == [[0.6, 0], [0.65, 0]]
    assert [len(r) for r in clusters(points, 0.1, keep, min_points=2)] == [3, 2, 2]
    assert clusters(np.empty((0, 2)), 0.1) == []


def test_obstacles_are_the_circles_not_the_walls():
    wall_x = 3.0
    wall = np.column_stack([np.full(40, wall_x), np.linspace(-1.0, 1.0, 40)])
    angles = np.linspace(math.pi - 0.9, math.pi + 0.9, 25)
    cone = np.array([2.0, 0.0]) + 0.183 * np.column_stack([np.cos(angles), np.sin(angles)])
    points = np.vstack([wall[:15], cone, wall[25:]])

    def wall_distance(xs, ys):
        return np.abs(xs - wall_x)

    settings = ObstaclesSettings()
    circles = circles_in_scan(points, wall_distance, settings)
    assert len(circles) == 1
    assert math.hypot(circles[0].x - 2.0, circles[0].y) < 0.01
    merged = merge([circles, circles, []])
    assert len(merged) == 1


def cast(grid, pose, angles, max_range=8.0):
    """Ranges from a pose to the grid's occupied cells (marching at a quarter cell)."""
    steps = np.arange(0.0, max_range, grid.resolution / 4)
    x, y, yaw = pose
    xs = x + np.cos(yaw + angles)[:, None] * steps
    ys = y + np.sin(yaw + angles)[:, None] * steps
    rows, cols = grid.to_cell(xs, ys)
    inside = grid.inside(rows, cols)
    hit = np.zeros(xs.shape, bool)
    hit[inside] = grid.occupied[rows[inside], cols[inside]]
    first = np.where(hit.any(axis=1), hit.argmax(axis=1), -1)
    return np.where(first >= 0, steps[first], np.inf)


@pytest.mark.parametrize(
    "true_pose",
    [(0.0, 0.0, 0.0), (3.0, 0.05, 0.1), (8.4, -1.5, -1.2), (11.5, -2.5, 1.57), (7.5, 0.5, -1.57)],
)
def test_scan_matching_recovers_the_pose_from_a_drifted_guess(room_map, true_pose):
    matcher = ScanMatcher(room_map)
    angles = np.linspace(-1.9, 1.9, 240)
    ranges = cast(room_map, true_pose, angles)
    rng = np.random.default_rng(0)
    ranges = ranges + rng.normal(0, 0.01, ranges.shape)
    points = matcher.beam_points(ranges, angles[0], angles[1] - angles[0])
    # Tracking: the prediction is a few cm off (the odometry's drift over a second or so).
    guess = (true_pose[0] + 0.03, true_pose[1] - 0.02, true_pose[2] + math.radians(2))
    fit = matcher.fit(points, guess)
    assert not fit.lost
    assert math.hypot(fit.pose[0] - true_pose[0], fit.pose[1] - true_pose[1]) < 0.03
    assert abs(math.remainder(fit.pose[2] - true_pose[2], math.tau)) < math.radians(1)


def test_costmap_settings_from_the_config():
    import yaml

    from tiago_routine.util.paths import config_file

    settings = CostmapSettings.from_config(
        yaml.safe_load(config_file("navigation.yaml").read_text())
    )
    assert settings.robot_radius == 0.275


def test_tracking_along_the_corridor_with_drifting_odometry(room_map):
    """Scan to scan (0.1 m apart) from the start through the corridor into the big room,
    with 3 % / 2 % odometry scale errors: the estimate stays within 3 cm and 1 degree."""
    matcher = ScanMatcher(room_map)
    angles = np.linspace(-1.9, 1.9, 240)
    waypoints = np.array([[0.0, 0.0], [6.9, 0.0], [6.9, -2.0]])
    truth = []
    for a, b in itertools.pairwise(waypoints):
        heading = math.atan2(b[1] - a[1], b[0] - a[0])
        for t in np.arange(0.0, np.linalg.norm(b - a), 0.1):
            truth.append((*(a + (b - a) / np.linalg.norm(b - a) * t), heading))
    rng = np.random.default_rng(1)
    estimate = truth[0]
    worst_xy, worst_yaw = 0.0, 0.0
    for before, after in itertools.pairwise(truth):
        # The odometry's increment in the robot frame, scaled (drift).
        dx, dy = after[0] - before[0], after[1] - before[1]
        c, s = math.cos(before[2]), math.sin(before[2])
        forward, side = (c * dx + s * dy) * 1.03, (-s * dx + c * dy) * 1.03
        turn = math.remainder(after[2] - before[2], math.tau) * 1.02
        c, s = math.cos(estimate[2]), math.sin(estimate[2])
        predicted = (
            estimate[0] + c * forward - s * side,
            estimate[1] + s * forward + c * side,
            estimate[2] + turn,
        )
        ranges = cast(room_map, after, angles) + rng.normal(0, 0.01, len(angles))
        fit = matcher.fit(matcher.beam_points(ranges, angles[0], angles[1] - angles[0]), predicted)
        estimate = predicted if fit.lost else fit.pose
        worst_xy = max(worst_xy, math.hypot(estimate[0] - after[0], estimate[1] - after[1]))
        worst_yaw = max(worst_yaw, abs(math.remainder(estimate[2] - after[2], math.tau)))
    assert worst_xy < 0.03 and worst_yaw < math.radians(1), (worst_xy, math.degrees(worst_yaw))


def test_local_clearance_sees_marks_made_since_the_last_update():
    costmap = Costmap(small_grid([]))
    costmap.mark_camera(np.array([[2.0, 1.5]]))  # no update(): the global field is stale
    fresh = costmap.local_clearance(1.5, 1.5)
    assert fresh(np.array([2.0]), np.array([1.2]))[0] == pytest.approx(0.3, abs=0.06)
    assert costmap.clearance(np.array([2.0]), np.array([1.2]))[0] > 1.0


def test_a_start_inside_the_lethal_margin_still_plans_out():
    costmap = Costmap(small_grid([(1.9, 0.0, 2.1, 3.0)]))
    path = plan(costmap, (1.55, 1.5), (0.5, 1.5))  # 0.35 m from the wall's face: margin zone
    assert path[-1].tolist() == [0.5, 1.5]


def test_localization_map_fits_the_true_walls_within_5_mm():
    """Scans ray-cast on the simulated walls (not on the grid): on /localization_map's 1 cm
    grid the fit lands on the truth; on the 5 cm planning map the cells' edges bias it 1-3 cm."""
    import mujoco

    from sim_bridge.scenario import load_scenario
    from sim_bridge.sensors import LaserScanner
    from sim_bridge.snapshot import place_robot
    from sim_bridge.world import build_world
    from tiago_routine.util.navigation_config import load_navigation_config
    from tiago_routine.util.planar import transform_points

    world = build_world(load_scenario("default"))
    data = world.make_data()
    scanner = LaserScanner(world.model)
    config = load_navigation_config()["map"]
    matcher = ScanMatcher(load_map(config["localization_resolution"], config["padding"]))
    laser_in_base = (0.202, 0.0, 0.0)  # robot.md §5
    for pose in ((7.55, -2.0, -math.pi / 2), (11.587, 0.45, -math.pi / 2), (3.0, 0.0, 0.0)):
        place_robot(world, data, *pose)
        mujoco.mj_forward(world.model, data)
        ranges = scanner.scan(data)
        points = matcher.beam_points(ranges, scanner.spec.angle_min, scanner.spec.angle_increment)
        fit = matcher.fit(transform_points(laser_in_base, points), pose)
        assert math.hypot(fit.pose[0] - pose[0], fit.pose[1] - pose[1]) < 0.005, (pose, fit.pose)
        assert abs(math.remainder(fit.pose[2] - pose[2], math.tau)) < math.radians(0.3)


def test_a_goal_in_a_narrow_bay_is_reached_with_the_goal_margin_only():
    """A bay 0.75 m wide (a pick approach between the table and a wall): its goal is 0.385 and
    0.415 m from the sides, inside the lethal margin but outside the goal margin."""
    settings = CostmapSettings.from_config(load_navigation_config())
    costmap = Costmap(small_grid([(2.0, 0.0, 4.0, 1.10), (2.0, 1.85, 4.0, 3.0)]), settings)
    lethal = settings.robot_radius + settings.inflation_margin
    assert settings.robot_radius + settings.goal_margin < 0.385 < 0.415 < lethal
    path = plan(costmap, (0.5, 1.46), (2.3, 1.46))
    assert path[-1].tolist() == [2.3, 1.46]
    with pytest.raises(GoalInCollisionError, match="in collision"):
        plan(costmap, (0.5, 1.46), (2.3, 1.3))  # 0.225 m from the bay's side


def test_a_3d_pose_goes_through_a_planar_frame_and_back():
    from scipy.spatial.transform import Rotation

    from tiago_routine.util.planar import inverse, transform_pose3d

    frame = (7.5, -2.0, -math.pi / 2)
    tag = Rotation.from_euler("xz", [0.3, 0.4])  # tilted: the rotation must compose, not add
    position, quaternion = transform_pose3d(frame, (0.66, 0.0, 0.8), tag.as_quat())
    assert np.allclose(position, (7.5, -2.66, 0.8))
    expected = Rotation.from_euler("z", -math.pi / 2) * tag
    assert Rotation.from_quat(quaternion).approx_equal(expected)
    back, back_q = transform_pose3d(inverse(frame), position, quaternion)
    assert np.allclose(back, (0.66, 0.0, 0.8))
    assert Rotation.from_quat(back_q).approx_equal(tag)


def test_localization_fits_a_scan_only_once_odometry_moved_or_turned_enough():
    from tiago_routine.operations.scan_matcher import ScanMatcherSettings, moved_enough

    settings = ScanMatcherSettings.from_config(load_navigation_config())
    assert settings.update_min_d == 0.02 and settings.update_min_a == 0.02
    last = (1.0, 2.0, math.pi - 0.005)
    assert moved_enough(None, last, settings)  # no fit yet
    assert not moved_enough(last, (1.01, 2.01, math.pi - 0.005), settings)  # standing, noise
    assert moved_enough(last, (1.02, 2.0, math.pi - 0.005), settings)
    assert moved_enough(last, (1.0, 2.0, -math.pi + 0.02), settings)  # across the wrap
    assert not moved_enough(last, (1.0, 2.0, -math.pi + 0.005), settings)
