"""Node A's routine (PickupDeliveryRoutine) on a scripted lab, no ROS: the survey, the order
of the visit, the recoveries (pick retries, delivery and observation pose alternatives) and
what the report says when a step cannot be done.

The lab plays the services: detection sees the objects on the side of the pick-up table the
robot stands at, a pick or a navigation goal fails when the test says so, placing puts the
held object on the table the robot faces."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml

from tiago_routine.models.navigation_models import Heading, PoseKind
from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.operations.approach_poses import (
    corner_pose,
    edge_depth,
    nearest_side,
    pick_approach,
    pick_approaches,
    pick_sides,
    table_distance,
)
from tiago_routine.operations.pickup_delivery_routine import PickupDeliveryRoutine
from tiago_routine.operations.routine_services import Detections, ServerLostError, StepError
from tiago_routine.operations.routine_settings import RoutineConfig
from tiago_routine.operations.table_crossing import waypoint
from tiago_routine.util.circle import Circle
from tiago_routine.util.paths import config_file
from tiago_routine.util.tree import depth_first

CONFIG = yaml.safe_load(config_file("routine.yaml").read_text())
ROOM = yaml.safe_load(config_file("room.yaml").read_text())
ROUTINE = RoutineConfig.from_config(CONFIG, ROOM)
# one spot scanned both ways (the observation of sessions before 17): the turns on the spot
TWO_WAYS = dataclasses.replace(
    ROUTINE, observation=[(11.0, -2.8, math.pi / 2), (11.0, -2.8, -math.pi / 2)]
)
CATALOG = load_catalog()
OBJECTS = {1: (8.10, -2.65), 2: (7.77, -3.34), 3: (7.52, -2.66)}  # the default scene
TABLES = {"red": (10.587, -0.354), "green": (11.587, -0.354), "blue": (12.587, -0.354)}
CONES = [(7.38, -0.77), (11.83, -3.07)]
ROBOT_RADIUS = 0.275
LASER_FIELD = 1.9199  # rad each side (facts/robot.md: the TiM571's +-110 deg)


class Lab:
    """The services Node A uses, scripted: ``fail_picks[id]`` picks of that object fail,
    goals near a point in ``blocked`` are aborted; a side sees the objects whose nearest edge
    it is, and those within ``view_depth`` of its own edge."""

    def __init__(
        self, fail_picks=None, blocked=(), hidden_tables=0, view_depth=0.0, tables=None,
        stop_short=None,
    ):  # fmt: skip
        self.view_depth = view_depth
        self.stop_short = stop_short  # m: a blocked goal leaves the robot this short of it
        self.tables = dict(tables or TABLES)
        self.objects = dict(OBJECTS)
        self.fail_picks = dict(fail_picks or {})
        self.lost_places = 0
        self.blocked = list(blocked)
        self.pose = (0.0, 0.0, 0.0)
        self.route: list[tuple[float, float]] = [(0.0, 0.0)]  # where the robot went
        self.goals: list[tuple[float, float]] = []  # the goals sent
        self.headings: list[tuple[str, float]] = []  # and their labels and yaws
        self.tried: list[tuple[float, float]] = []  # and those refused
        self.held: int | None = None
        self.placed: list[tuple[int, str]] = []  # (id, colour of the table it went on)
        self.place_poses: list[tuple[float, float]] = []
        self.statuses: list[str] = []
        self.asked: list[tuple[int, ...]] = []  # each detection's expected ids
        self.pick_poses: dict[int, tuple[float, float, float]] = {}
        self.remembered: dict[int, set[int]] = {}  # each pick's ids from earlier views
        self.hidden_tables = hidden_tables  # detect_tables calls that find too few tables
        self.scan_poses: list[tuple[float, float]] = []
        self.scan_yaws: list[float] = []
        self.clock = 0.0
        self.passing = False
        self.depth = True
        self.looks = 0  # calls of unexplained
        self.routes: list = []  # route_costs calls: (origin, points, obstacles)
        self.hidden_from: dict[str, set[int]] = {}  # side: the objects its depth look misses

    def navigate(self, x, y, yaw, label, passed=None):
        self.clock += 10.0
        self.tried.append((x, y))
        if any(math.hypot(x - bx, y - by) < 0.05 for bx, by in self.blocked):
            if self.stop_short is not None:
                px, py, _ = self.pose
                heading = math.atan2(y - py, x - px)
                gap = math.hypot(x - px, y - py) - self.stop_short
                self.pose = (px + gap * math.cos(heading), py + gap * math.sin(heading), heading)
            raise StepError(f"navigation to {label} ({x:.2f}, {y:.2f}): goal in collision")
        self.goals.append((x, y))
        self.headings.append((label, yaw))
        self.passing = passed is not None
        if passed:  # straight at the waypoint until it counts as passed, else turning there
            px, py, _ = self.pose
            heading = math.atan2(y - py, x - px)
            for t in np.linspace(0.0, 1.0, 200):
                rx, ry = px + t * (x - px), py + t * (y - py)
                if passed(rx, ry, heading):
                    break
            else:
                rx, ry, heading = x, y, yaw
            x, y, yaw = rx, ry, heading
        self.pose = (x, y, yaw)
        self.route.append((x, y))

    def _stopped(self):
        assert not self.passing, "a waypoint passed must be followed by a navigation goal"

    def _facing_pick_table(self) -> str | None:
        table = ROUTINE.table
        x, y, yaw = self.pose
        side = nearest_side(table, x, y)
        facing = math.atan2(table.y - y, table.x - x)
        near = max(abs(x - table.x), abs(y - table.y)) < table.half + table.stand_off + 0.05
        return side if near and abs(math.remainder(yaw - facing, math.tau)) < 1.0 else None

    def detect(self, expected_ids=()):
        self._stopped()
        self.clock += 5.0
        self.asked.append(tuple(expected_ids))
        side = self._facing_pick_table()
        seen = {
            tag_id: position
            for tag_id, position in self.objects.items()
            if side
            and (
                nearest_side(ROUTINE.table, *position) == side
                or edge_depth(ROUTINE.table, *position, side) <= self.view_depth
            )
        }
        return Detections(raw=None, positions=seen, message="" if seen else "no tags seen")

    def pick(self, target, detections, remembered):
        self._stopped()
        self.clock += 30.0
        assert target in detections.positions
        if self.held is not None:  # as Node C answers
            raise StepError(f"already holding {self.held}; place it first")
        assert not set(remembered) & set(detections.positions)
        self.remembered[target] = set(remembered)
        self.pick_poses[target] = self.pose
        if self.fail_picks.get(target, 0) > 0:
            self.fail_picks[target] -= 1
            raise StepError("no grasp candidate could be executed")
        self.held = target
        del self.objects[target]

    def place(self, target):
        self._stopped()
        self.clock += 20.0
        assert self.held == target
        if self.lost_places > 0:  # Node C dies mid-place; respawned, it still holds it
            self.lost_places -= 1
            raise ServerLostError("place: the /object_manipulation action server went away")
        x, y, yaw = self.pose
        reach = ROUTINE.delivery_stand_off
        ahead = (x + reach * math.cos(yaw), y + reach * math.sin(yaw))
        colour, (tx, ty) = min(self.tables.items(), key=lambda t: math.dist(t[1], ahead))
        assert math.dist(ahead, (tx, ty)) < 0.05, f"placing beside the {colour} table"
        self.placed.append((target, colour))
        self.place_poses.append((x, y))
        self.held = None

    def scan_circles(self):
        """The tables and cones within the laser's field of the current pose."""
        self._stopped()
        x, y, yaw = self.pose
        self.scan_poses.append((x, y))
        self.scan_yaws.append(yaw)
        radius = ROOM["delivery_table"]["radius"]
        circles = [Circle(cx, cy, ROOM["cone"]["radius"]) for cx, cy in CONES]
        circles += [Circle(cx, cy, radius) for cx, cy in self.tables.values()]
        return [
            c
            for c in circles
            if abs(math.remainder(math.atan2(c.y - y, c.x - x) - yaw, math.tau)) <= LASER_FIELD
        ]

    def detect_tables(self, circles):
        if self.hidden_tables > 0:
            self.hidden_tables -= 1
            raise StepError("2 circle(s) of radius 0.21 m; 3 delivery tables needed")
        found = {
            colour: next((c for c in circles if math.dist((c.x, c.y), (x, y)) < 0.05), None)
            for colour, (x, y) in self.tables.items()
        }
        if None in found.values():
            raise StepError(f"{sum(c is not None for c in found.values())} circle(s) of radius")
        return found

    def unexplained(self, tags):
        """The objects (and obstacles) on the table with no tag near them; all of them, as a
        depth frame of the whole top would show (``depth`` False: no camera)."""
        self._stopped()
        if not self.depth:
            raise StepError("no /xtion/depth_registered/image_raw within 3.0 s")
        self.looks += 1
        hidden = self.hidden_from.get(self._facing_pick_table(), set())
        return [
            (*p, CATALOG[tag_id].height)
            for tag_id, p in self.objects.items()
            if all(math.dist(p, t) > 0.03 for t in tags) and tag_id not in hidden
        ]

    def wall_clearance(self, x, y):
        return 10.0

    def route_costs(self, origin, points, obstacles):
        """Straight-line lengths (the lab has no divider); ``routes`` records each call."""
        origin = origin or self.pose[:2]
        self.routes.append((tuple(origin), list(points), list(obstacles)))
        return [math.dist(origin, p) for p in points]

    def status(self, text):
        self.statuses.append(text)

    def where(self):
        return self.pose

    def plan_to(self, x, y):
        """Straight there (the lab has no divider)."""
        return [self.pose[:2], (x, y)]

    def sim_time(self):
        return self.clock


def run(lab: Lab, order=(2, 3, 1), extra=True, config=ROUTINE):
    routine = PickupDeliveryRoutine(lab, config, CATALOG, extra, clock=lambda: lab.clock)
    return routine.run(list(order))


def distance_to_table_top(x: float, y: float) -> float:
    table = ROUTINE.table
    dx = max(abs(x - table.x) - table.half, 0.0)
    dy = max(abs(y - table.y) - table.half, 0.0)
    return math.hypot(dx, dy)


def test_every_object_is_delivered_in_order_to_its_colour():
    lab = Lab()
    report = run(lab)
    assert report.delivered == 3 and report.error == ""
    assert lab.placed == [(2, "green"), (3, "red"), (1, "blue")]
    assert report.tables_source == "extra part"
    assert [o.pick_attempts for o in report.objects] == [1, 1, 1]
    # The triangle stands at the south edge, its tag unseen from the north side: the depth
    # camera's body there sends the survey to the south side next.
    assert looked_from(report) == ["north", "south"]
    # Surveying, Node B sweeps only for the objects not seen yet; at a pick-up pose for the
    # target and what was seen near it (the hexagon and the cube are over 0.7 m away). The
    # triangle is picked from the south survey pose: that survey's sweep serves its pick.
    assert lab.asked[:3] == [(2, 3, 1), (2,), (3,)]
    steps = report.steps
    assert steps.index("*P1") < steps.index("*O1") < steps.index("*D1") < steps.index("*P2")
    assert steps.count("*O1") == 3  # on every object's branch; the tables are found once
    assert sum("extra part: looking" in s for s in lab.statuses) == 1
    assert set(report.phases) >= {"navigation", "detection", "pick", "observation", "place"}


def looked_from(report) -> list[str]:
    """The sides surveyed, in turn: the report's survey legs."""
    return [leg["label"].split()[1] for leg in report.legs if leg["label"].startswith("survey")]


def test_a_body_with_no_tag_seen_sends_the_survey_to_its_nearest_side():
    """The default scene's order: the triangle's tag, unseen from the north side, where the
    hexagon was found. Back from the blue table (east), the robot surveys the south side
    first, the nearest to the untagged body the depth camera saw; without a depth frame,
    clockwise from where it is (east first)."""
    lab = Lab()
    assert looked_from(run(lab, order=(1, 2, 3))) == ["north", "south"]
    assert lab.looks == 1  # after the north survey only: the south one saw every object
    assert any("bodies with no tag seen at (7.77, -3.34, 3 cm high)" in s for s in lab.statuses)
    blind = Lab()
    blind.depth = False
    report = run(blind, order=(1, 2, 3))
    assert report.delivered == 3
    assert looked_from(report) == ["north", "east", "south"]
    assert any("no look at the table's top" in s for s in blind.statuses)


def test_an_untagged_body_by_the_west_edge_sends_the_survey_round_the_other_way():
    lab = Lab()
    lab.objects[2] = (7.45, -3.00)  # by the west edge: clockwise it would be the last side
    report = run(lab, order=(2, 1, 3))
    assert report.delivered == 3
    assert looked_from(report) == ["north", "west"]


def test_the_survey_goes_first_to_the_side_of_the_body_as_high_as_the_target():
    """bench_routine seed 2: nothing seen from the north, untagged bodies by the east, south
    and west edges; clockwise the robot surveyed east and south (~45 s) before the west side,
    where the triangle stood. Of the bodies, the 3 cm high one is the triangle's."""
    lab = Lab()
    lab.objects = {2: (7.48, -3.15), 3: (7.90, -3.35), 1: (8.20, -3.00)}  # west, south, east
    report = run(lab, order=(2, 3, 1))
    assert report.delivered == 3
    assert looked_from(report)[:2] == ["north", "west"]


def test_a_body_seen_from_an_earlier_side_still_guides_the_survey():
    """bench_routine seed 2: the cube's body, seen from the north, was hidden from the west,
    where the triangle was picked; the bodies of the last look alone sent the cube's survey
    east (25 s) before the south side it stood by."""
    lab = Lab()
    lab.objects = {2: (7.48, -3.15), 3: (7.90, -3.35), 1: (8.20, -3.00)}  # west, south, east
    lab.hidden_from = {"west": {3}}
    report = run(lab, order=(2, 3, 1))
    assert report.delivered == 3
    assert looked_from(report)[:3] == ["north", "west", "south"]


def test_a_robot_already_within_reach_of_the_object_picks_from_where_it_surveyed():
    lab = Lab()
    run(lab, order=(2, 3, 1))
    table = ROUTINE.table
    south = pick_approach(table, table.x, table.y, lab.wall_clearance, "south")
    # The triangle is 5.5 cm from in line with the south survey pose: no shift.
    assert lab.pick_poses[2] == (pytest.approx(south.x), pytest.approx(south.y), south.yaw)
    assert not any("green_triangle: to the pick-up pose" in s for s in lab.statuses)
    # The hexagon, 0.275 m from the middle of the north side, is picked in line.
    assert lab.pick_poses[1][0] == pytest.approx(OBJECTS[1][0])


def test_each_pick_has_the_objects_seen_from_earlier_views_in_its_scene():
    # A CI run: the cube, seen from the survey but out of view at the hexagon's pick-up pose,
    # was not in that pick's planning scene, and the arm knocked it over.
    lab = Lab()
    run(lab, order=(2, 3, 1))
    # The triangle is picked from the south; the north side's objects were seen surveying.
    assert lab.remembered[2] == {1, 3}
    assert lab.remembered[3] == set()  # the cube's pick sees the hexagon; the triangle is gone
    assert lab.remembered[1] == set()


def test_a_pick_up_pose_looks_for_the_target_and_the_tags_seen_near_it():
    lab = Lab(fail_picks={1: 1})  # its first pick, with the survey's sweep, fails
    lab.objects[3] = (7.75, -2.66)  # the cube 0.35 m from the hexagon (the view radius 0.5)
    run(lab, order=(1, 3, 2))
    picks = [asked for asked in lab.asked if asked and asked[0] in (1, 3)]
    # Surveying asks for all three; at the hexagon's pose for it and the cube; then the cube
    # alone (the hexagon is gone); the triangle (0.7 m off) never with them.
    assert picks[1:] == [(1, 3), (3,)]
    assert ROUTINE.pick_view_radius == 0.5


def test_a_pick_up_pose_does_not_look_for_a_neighbour_its_side_never_saw():
    lab = Lab(fail_picks={2: 1})  # the retry detects afresh from the south
    lab.objects[3] = (7.77, -2.90)  # 0.44 m north of the triangle: seen from the north only
    report = run(lab, order=(1, 2, 3))
    assert report.delivered == 3
    # the south survey's sweep for it, then the retry's: without the cube (was (2, 3))
    assert [asked for asked in lab.asked if asked and asked[0] == 2] == [(2,), (2,)]


def test_no_leg_of_the_route_crosses_the_pick_up_table():
    lab = Lab()
    run(lab, order=(2, 1, 3))
    for (ax, ay), (bx, by) in zip(lab.route, lab.route[1:], strict=False):
        for t in np.linspace(0.0, 1.0, 200):
            x, y = ax + t * (bx - ax), ay + t * (by - ay)
            if math.dist((x, y), (ax, ay)) > 4.0 and math.dist((x, y), (bx, by)) > 4.0:
                continue  # long legs to and from the delivery half are move_base's to plan
            assert distance_to_table_top(x, y) > ROBOT_RADIUS, (
                f"leg ({ax:.2f}, {ay:.2f}) -> ({bx:.2f}, {by:.2f}) crosses the table"
            )


def test_back_from_the_delivery_half_the_crossing_is_left_out_only_when_the_plan_keeps_clear():
    lab = Lab()
    report = run(lab, order=(1, 3, 2))  # the hexagon, then the cube: both from the north
    labels = [leg["label"] for leg in report.legs]
    assert labels[labels.index("*D1") + 1] == "*P2"  # the straight plan keeps clear

    class CornerLab(Lab):
        def plan_to(self, x, y):  # by the table's north-east corner
            table = ROUTINE.table
            corner = (table.x + table.half + 0.2, table.y + table.half + 0.2)
            return [self.pose[:2], corner, (x, y)]

    lab = CornerLab()
    report = run(lab, order=(1, 3, 2))
    labels = [leg["label"] for leg in report.legs]
    assert labels[labels.index("*D1") + 1] == "crossing northeast"
    assert report.delivered == 3


def test_the_table_is_left_by_the_corner_of_the_cheaper_way_round():
    """Bench seed 8: from the west side to the observation spot south-east, by the
    north-west corner (round the table's north and a cone: 25.6 s)."""
    lab = Lab()
    lab.objects[3] = (7.45, -3.0)  # the cube at the west edge: picked from the west side
    report = run(lab, order=(3, 1, 2))
    assert report.delivered == 3
    labels = [leg["label"] for leg in report.legs]
    assert labels[labels.index("observation") - 1] == "crossing southwest"


def test_the_crossing_poses_are_passed_and_every_other_goal_is_reached():
    lab = Lab()
    report = run(lab, order=(2, 1, 3))
    assert report.delivered == 3
    passed = [leg["label"] for leg in report.legs if leg["passed"]]
    reached = [leg["label"] for leg in report.legs if not leg["passed"]]
    assert passed and all(label.startswith("crossing") or label == "*C" for label in passed)
    assert not any(label.startswith("crossing") or label == "*C" for label in reached)
    assert all(leg["sim"] == 10.0 for leg in report.legs)  # the lab's 10 s a goal


def test_the_crossings_are_n_nodes_of_the_tree_above_the_step_that_passed_them():
    """The report's steps are the visited tree's depth-first order, the crossings in it as the
    original's N nodes (numbered as passed) before the step whose way they are on; each is
    driven to heading for the pose after it."""
    lab = Lab()
    routine = PickupDeliveryRoutine(lab, ROUTINE, CATALOG, True, clock=lambda: lab.clock)
    report = routine.run([2, 3, 1])
    assert report.delivered == 3
    visited = list(depth_first(routine.tree))
    assert [s.label for s in visited] == report.steps
    crossings = [s for s in visited if s.heading is Heading.TOWARDS_NEXT]
    legs = [leg["label"] for leg in report.legs if leg["label"].startswith("crossing")]
    assert [s.label for s in crossings] == [f"N{k}" for k in range(1, len(legs) + 1)]
    assert [f"crossing {s.where}" for s in crossings] == legs
    assert all(s.kind is PoseKind.CROSSING and s.resolved for s in crossings)
    # the triangle's survey crosses from the north side to the south: its N steps come first
    assert report.steps[:4] == ["*S", "*C", "N1", "N2"] and report.steps[4] == "*P1"
    for k, (label, yaw) in enumerate(lab.headings[:-1]):
        if label.startswith("crossing"):
            (x, y), (nx, ny) = lab.goals[k], lab.goals[k + 1]
            assert yaw == pytest.approx(math.atan2(ny - y, nx - x))


def test_a_crossing_pose_counts_as_passed_only_with_the_way_on_clear_of_the_table():
    """The south-east crossing on the way to the south side (a routine run: passed early
    coming south, the robot cut the table's corner and was blocked, 20 s of recoveries)."""
    table = ROUTINE.table
    cx, cy = corner_pose(table, "southeast", lambda x, y: 10.0)
    south = pick_approach(table, table.x, table.y, lambda x, y: 10.0, "south")
    passed = waypoint(ROUTINE, cx, cy, (south.x, south.y))
    west = math.pi
    # Coming south down the east side: not while heading south (the turn west would cut the
    # corner), once turned at the crossing; from the east, 0.2 m short already.
    assert not passed(cx, cy + 0.2, -math.pi / 2)
    assert passed(cx, cy, west) and passed(cx + 0.2, cy, west)
    assert not passed(cx + ROUTINE.pass_radius + 0.05, cy, west)  # not near enough yet
    # A crossing drawn in by a wall near: short of it on the table's side, heading on, the
    # way on would pass the corner within the lethal radius.
    dx, dy = corner_pose(table, "southeast", lambda x, y: 0.0)
    inward = (dx - 0.2, dy + 0.2)
    assert table_distance(table, inward, (south.x, south.y)) < table.wall_clearance
    assert not waypoint(ROUTINE, dx, dy, (south.x, south.y))(*inward, west)


def test_a_failed_pick_is_retried_after_a_new_detection():
    lab = Lab(fail_picks={3: 1})
    report = run(lab)
    assert report.delivered == 3
    red = next(o for o in report.objects if o.id == 3)
    assert red.pick_attempts == 2 and red.reason == ""


def test_a_place_cut_short_by_node_c_dying_is_placed_again_and_only_once():
    lab = Lab()
    lab.lost_places = 1
    report = run(lab)
    assert report.delivered == 3 and len(lab.placed) == 3
    assert any("went away; placing again" in s for s in lab.statuses)
    lab = Lab()
    lab.lost_places = 2  # gone again: reported, not retried for ever
    report = run(lab)
    first = report.objects[0]
    assert not first.delivered and "went away" in first.reason


def test_an_object_that_cannot_be_picked_is_reported_and_the_routine_goes_on():
    lab = Lab(fail_picks={3: ROUTINE.pick_attempts})
    report = run(lab)
    red = next(o for o in report.objects if o.id == 3)
    assert (red.picked, red.delivered) == (False, False)
    assert "no grasp candidate" in red.reason
    assert lab.placed == [(2, "green"), (1, "blue")]
    assert report.delivered == 2
    assert any("red_cube cannot be picked" in s for s in lab.statuses)


def test_an_unreachable_delivery_pose_gives_way_to_the_next_best():
    probe = Lab()
    run(probe, order=(1, 2, 3))
    lab = Lab(blocked=[probe.place_poses[0]])  # the best pose at the blue table
    report = run(lab, order=(1, 2, 3))
    assert report.delivered == 3
    assert lab.placed[0] == (1, "blue")
    assert math.dist(lab.place_poses[0], probe.place_poses[0]) > 0.3


def test_a_delivery_pose_is_chosen_by_its_route_there_and_on_among_the_clear_ones():
    """The clearest side of the red table was its north one, 16 s round the divider from the
    observation spot where the south one was 5 s away: among the poses clear by
    DOCK_CLEARANCE the cheapest route wins (there, plus on to the next pick-up pose when the
    next object was seen)."""
    lab = Lab()
    report = run(lab, order=(1, 3, 2))
    assert report.delivered == 3
    ranking = [r for r in lab.routes if len(r[2]) > 1]  # not the leaving corners' (the table)
    first, second = ranking[0], ranking[1]
    # Blue first, from the observation spot; red's tag was seen in the same survey: the
    # ranking adds the way on to red's pick-up pose.
    origin, points, obstacles = first
    assert origin == pytest.approx(ROUTINE.observation[0][:2])
    assert second[1] == points
    onward = second[0]
    assert math.dist(onward, (OBJECTS[3][0], -2.0)) < 0.1  # red's pick-up pose, north side
    best = min(points, key=lambda p: math.dist(origin, p) + math.dist(onward, p))
    assert lab.place_poses[0] == pytest.approx(best)
    blue = TABLES["blue"]
    assert any(math.dist((x, y), blue) < 1e-6 for x, y, _ in obstacles)  # its own table
    table = (ROUTINE.table.x, ROUTINE.table.y)
    assert any(math.dist((x, y), table) < 1e-6 for x, y, _ in obstacles)  # the pick-up table
    assert all(
        min(math.dist(p, t) for t in TABLES.values()) - 0.21 >= 0.45 - 1e-6 for p in points
    )  # only the clear ones are ranked
    # Red's way on is unknown (green's tag faces south, not seen yet), green is the last: one
    # route call for each.
    assert len(ranking) == 4


def test_the_tables_all_in_the_first_view_end_the_observation_without_a_turn():
    lab = Lab()
    report = run(lab)
    assert report.delivered == 3 and report.tables_source == "extra part"
    assert lab.scan_yaws == [pytest.approx(ROUTINE.observation[0][2])]


def test_an_unreachable_observation_pose_gives_way_to_an_alternative():
    x, y, _ = ROUTINE.observation[0]
    lab = Lab(blocked=[(x, y)])
    report = run(lab)
    assert report.delivered == 3
    assert any("observation pose unreachable" in s for s in lab.statuses)
    ax, ay = ROUTINE.observation_alternatives[0]
    assert lab.scan_poses[0] == (pytest.approx(ax), pytest.approx(ay))
    # The alternative keeps the replaced pose's heading.
    assert lab.scan_yaws[0] == pytest.approx(ROUTINE.observation[0][2])


def test_a_robot_stopped_near_an_observation_spot_it_cannot_reach_scans_from_there():
    """bench_observation seed 1: a table on the first spot and on both spares."""
    x, y, yaw = ROUTINE.observation[0]
    lab = Lab(blocked=[(x, y), *ROUTINE.observation_alternatives], stop_short=0.6)
    report = run(lab)
    assert report.delivered == 3, report.error
    assert math.dist(lab.scan_poses[0], (x, y)) == pytest.approx(0.6)
    assert lab.scan_yaws[0] == pytest.approx(yaw)  # turned to the spot's heading
    assert not any(
        math.dist(p, s) < 0.05 for p in lab.tried for s in ROUTINE.observation_alternatives
    )
    assert any("scanning from where the robot stopped" in s for s in lab.statuses)


def test_the_other_way_turns_at_the_spare_spot_reached_not_at_a_spot_known_unreachable():
    """bench_routine seed 7: the observation spot blocked (a table beside it), the first spare
    reached, a table south out of view; the other heading went back to the blocked spot, then
    to the second spare (blocked too) and the routine stopped with 0 of 3 delivered."""
    x, y, _ = TWO_WAYS.observation[0]
    first, second = TWO_WAYS.observation_alternatives[:2]
    tables = {"red": (10.587, -0.354), "green": (11.587, -0.354), "blue": (12.6, -4.0)}
    lab = Lab(blocked=[(x, y), second], tables=tables)
    report = run(lab, config=TWO_WAYS)
    assert report.delivered == 3, report.error
    assert lab.scan_poses == [pytest.approx(first)] * 2  # turned on the spot it reached
    assert sum(math.hypot(gx - x, gy - y) < 0.05 for gx, gy in lab.tried) == 1


def test_a_spare_observation_spot_with_a_table_on_it_is_skipped_without_driving_there():
    """bench_routine seed 2: the blue table stood on the first spare spot (11.3, -1.9); the
    scans had seen it, yet move_base was sent there twice (~10 s of driving and recovery
    before each refusal)."""
    first, second = ROUTINE.observation_alternatives[:2]
    tables = {"red": (11.587, -0.354), "green": (12.587, -0.354), "blue": (11.4, -1.75)}
    lab = Lab(hidden_tables=3, tables=tables)  # the tables told only from the second spare
    report = run(lab)
    assert report.delivered == 3, report.error
    assert all(math.dist(p, first) > 0.05 for p in lab.tried)
    assert any(math.dist(p, second) < 0.05 for p in lab.scan_poses)
    assert any("from the spot (11.30, -1.90)" in s for s in lab.statuses)


def test_a_table_out_of_the_first_view_is_seen_from_the_second_spot():
    # south-west of the first spot: behind the robot facing north-east
    lab = Lab(tables={"red": (10.587, -0.354), "green": (11.587, -0.354), "blue": (10.6, -4.0)})
    report = run(lab)
    assert report.delivered == 3
    assert lab.scan_poses == [pytest.approx(p[:2]) for p in ROUTINE.observation]
    assert lab.scan_yaws == [pytest.approx(p[2]) for p in ROUTINE.observation]
    assert not any("looking again from" in s for s in lab.statuses)


def test_a_table_out_of_the_first_view_makes_the_robot_scan_the_other_way():
    lab = Lab(tables={"red": (10.587, -0.354), "green": (11.587, -0.354), "blue": (12.6, -4.0)})
    report = run(lab, config=TWO_WAYS)
    assert report.delivered == 3
    (ax, ay), (bx, by) = lab.scan_poses
    assert (ax, ay) == (bx, by)  # turned on the spot
    assert abs(math.remainder(lab.scan_yaws[1] - lab.scan_yaws[0] - math.pi, math.tau)) < 1e-9
    assert not any("looking again from" in s for s in lab.statuses)


def test_tables_missing_after_both_ways_are_looked_for_from_a_spare_spot_not_again():
    lab = Lab(hidden_tables=2)
    report = run(lab, config=TWO_WAYS)
    assert report.delivered == 3
    assert sum("looking again from" in s for s in lab.statuses) == 1
    # turning round at the spot would face the first heading again: no new look
    assert lab.scan_poses[2] == pytest.approx(TWO_WAYS.observation_alternatives[0])
    assert lab.scan_yaws[2] == pytest.approx(TWO_WAYS.observation[0][2])
    looks = [
        (round(x, 3), round(y, 3), round(yaw, 3))
        for (x, y), yaw in zip(lab.scan_poses, lab.scan_yaws, strict=True)
    ]
    assert len(set(looks)) == len(looks)


def test_a_table_hidden_behind_another_is_looked_for_from_the_spare_spots_both_ways():
    lab = Lab(hidden_tables=3)
    report = run(lab, config=TWO_WAYS)
    assert report.delivered == 3
    assert lab.scan_poses[3] == pytest.approx(TWO_WAYS.observation_alternatives[0])
    assert lab.scan_yaws[3] == pytest.approx(TWO_WAYS.observation[1][2])


def test_tables_missing_from_both_spots_are_looked_for_turned_round_then_from_the_spares():
    lab = Lab(hidden_tables=2)
    report = run(lab)
    assert report.delivered == 3
    x, y, yaw = ROUTINE.observation[-1]
    assert lab.scan_poses[2] == pytest.approx((x, y))  # turned round where it stands
    assert abs(math.remainder(lab.scan_yaws[2] - yaw - math.pi, math.tau)) < 1e-9


def test_tables_still_missing_stop_the_routine_with_the_reason_for_every_object():
    lab = Lab(hidden_tables=99)
    report = run(lab)
    assert report.delivered == 0 and lab.placed == []
    assert "delivery tables not found" in report.error
    assert all("delivery tables not found" in o.reason for o in report.objects)


def test_without_the_extra_part_the_tables_come_from_config():
    lab = Lab()
    report = run(lab, extra=False)
    assert report.delivered == 3
    assert report.tables_source == "config"
    assert not any(step.lstrip("*~").startswith("O") for step in report.steps)


def test_a_blocked_corridor_stops_the_routine_with_the_reason():
    x, y, _ = ROUTINE.corridor_exit
    lab = Lab(blocked=[(x, y)])
    report = run(lab)
    assert report.delivered == 0 and lab.placed == []
    assert "goal in collision" in report.error
    assert lab.statuses[-1].startswith("stopped:")


def test_an_object_within_reach_of_the_survey_pose_is_picked_from_there_then_in_line():
    """The blue hexagon stands 0.27 m along the edge from the north survey pose: picked from
    there (the shift cost 7 s); when that pick fails the robot moves in line with it."""
    table = ROUTINE.table
    survey = pick_approach(table, table.x, table.y, lambda x, y: 10.0, "north")
    lab = Lab()
    run(lab, order=(1, 2, 3))
    assert lab.pick_poses[1][:2] == pytest.approx((survey.x, survey.y))
    # with the survey's sweep from there: no second one before the pick (3 views, ~5 s)
    assert lab.asked[:2] == [(1, 2, 3), (2,)]
    assert any("detected by the survey from here" in s for s in lab.statuses)
    lab = Lab(fail_picks={1: 1})
    report = run(lab, order=(1, 2, 3))
    assert report.delivered == 3 and report.objects[0].pick_attempts == 2
    assert lab.pick_poses[1][0] == pytest.approx(OBJECTS[1][0])  # the retry: in line
    assert lab.asked[1][0] == 1  # detected afresh there


def test_an_unreachable_pick_up_pose_gives_way_to_one_shifted_along_the_edge():
    probe = Lab(fail_picks={1: 1})  # the first try from the survey pose: then in line
    run(probe, order=(1, 2, 3))
    blue_pose = next(p for p in probe.route if abs(p[0] - OBJECTS[1][0]) < 1e-6)  # in line
    lab = Lab(blocked=[blue_pose], fail_picks={1: 1})
    report = run(lab, order=(1, 2, 3))
    assert report.delivered == 3
    assert any("pick-up pose unreachable" in s for s in lab.statuses)
    reached = [p for p in lab.route if abs(p[1] - blue_pose[1]) < 1e-6]
    assert any(abs(abs(p[0] - blue_pose[0]) - 0.1) < 1e-6 for p in reached)


def test_an_object_near_a_corner_is_picked_from_the_other_edge_when_its_side_is_blocked():
    table = ROUTINE.table
    assert pick_sides(table, *OBJECTS[3]) == ["north", "west"]  # 0.13 and 0.15 m in
    assert pick_sides(table, *OBJECTS[2]) == ["south"]  # 0.10 m from the south edge only
    north = pick_approaches(table, *OBJECTS[3], lambda x, y: 10.0, side="north")
    survey = pick_approach(table, table.x, table.y, lambda x, y: 10.0, "north")
    blocked = [(p.x, p.y) for p in north] + [(survey.x, survey.y)]  # red is in reach from it
    lab = Lab(blocked=blocked, view_depth=table.reach_depth)
    report = run(lab, order=(3, 1, 2))
    assert report.delivered == 3
    x, y, yaw = lab.pick_poses[3]
    assert nearest_side(table, x, y) == "west" and y == pytest.approx(OBJECTS[3][1])
    assert yaw == pytest.approx(0.0)  # facing east, into the table
    assert any("to the pick-up pose (west side)" in s for s in lab.statuses)


def test_an_unreachable_survey_side_is_skipped():
    table = ROUTINE.table
    north = (table.x, table.y + table.half + table.stand_off)  # the survey's north view
    lab = Lab(blocked=[north])
    report = run(lab, order=(2, 3, 1))
    assert any("survey north unreachable" in s for s in lab.statuses)
    # The triangle is seen from the south; red and blue stand at the north edge, which the
    # lab lets the robot see only from the north: they are reported, not guessed.
    assert lab.placed == [(2, "green")]
    for entry in report.objects[1:]:
        assert "was not seen from any side" in entry.reason


def test_pick_approaches_shift_along_the_edge_within_it():
    table = ROUTINE.table
    x, y = table.x + table.half - 0.05, table.y + table.half - 0.02  # north, near the NE corner
    first, *others = pick_approaches(table, x, y, open_room)
    assert first.y == pytest.approx(table.y + table.half + table.stand_off)
    assert sorted(round(p.x - first.x, 3) for p in others) == [-0.1, 0.05]  # clipped at the corner
    assert all(p.y == first.y and p.yaw == first.yaw for p in others)


def open_room(x: float, y: float) -> float:
    return 10.0


def test_an_unreachable_crossing_pose_sends_the_robot_round_the_other_end():
    northeast = corner_pose(ROUTINE.table, "northeast", open_room)
    lab = Lab(blocked=[northeast])  # north to east and south goes round the east end first
    report = run(lab, order=(2, 3, 1))
    assert report.delivered == 3
    assert any("round the table's other end" in s for s in lab.statuses)
    northwest = corner_pose(ROUTINE.table, "northwest", open_room)
    assert pytest.approx(northwest) in lab.goals
