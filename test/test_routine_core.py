"""Node A's pure parts: the tree and its depth-first visit, the heading rule, approach and
crossing poses, the docking poses, and the extra part's colour classification and one-to-one
assignment. No ROS master."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import yaml

from tiago_routine.adapters.delivery_tables_detector import DeliveryTablesDetector
from tiago_routine.models.navigation_models import (
    Heading,
    NavigationStep,
    PoseKind,
    heading_towards,
)
from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.models.objects_models import delivery_tables
from tiago_routine.operations.approach_poses import (
    PickTable,
    corner_pose,
    delivery_approaches,
    nearest_side,
    pick_approach,
    side_route,
)
from tiago_routine.operations.computer_vision_utils import (
    DeliveryTablesError,
    TablesSettings,
    assign_colours,
    colour_fractions,
    project,
    table_candidates,
    tell_colours,
)
from tiago_routine.operations.navigation_tree import build_tree
from tiago_routine.operations.routine_settings import RoutineConfig
from tiago_routine.util.circle import Circle
from tiago_routine.util.paths import config_file
from tiago_routine.util.tree import Tree, depth_first

CONFIG = yaml.safe_load(config_file("routine.yaml").read_text())
ROOM = yaml.safe_load(config_file("room.yaml").read_text())
TABLE = PickTable(7.825, -2.983, 0.4565)
COLOURS = ["blue", "green", "red"]
RGB = {"red": (204, 26, 26), "green": (26, 166, 38), "blue": (26, 51, 217), "wood": (158, 115, 71)}


def open_room(x: float, y: float) -> float:
    return 10.0


def test_depth_first_visits_preorder_left_to_right():
    root = Tree("a")
    b = root.add("b")
    b.add_chain(["c", "d"])
    root.add("e").add("f")
    assert list(depth_first(root)) == ["a", "b", "c", "d", "e", "f"]
    n = root.interpose(b, "n")  # a node put between a node and its child
    assert root.children[0] is n and n.children == [b]
    assert list(depth_first(root)) == ["a", "n", "b", "c", "d", "e", "f"]


def test_tree_from_the_order_has_one_branch_per_object_in_order():
    config = RoutineConfig.from_config(CONFIG, ROOM)
    tree = build_tree([3, 1, 2], load_catalog(), config, extra_points=True)
    labels = [s.label for s in depth_first(tree)]
    assert labels == [
        "*S", "*C",
        "*P1", "*O1", "*O2", "*D1",
        "*P2", "*O1", "*O2", "*D2",
        "*P3", "*O1", "*O2", "*D3",
    ]  # fmt: skip
    corridor = tree.children[0]
    assert [b.value.target for b in corridor.children] == [3, 1, 2]
    assert [b.value.colour for b in corridor.children] == ["red", "blue", "green"]
    plain = [s.kind for s in depth_first(build_tree([2, 3, 1], load_catalog(), config, False))]
    assert PoseKind.OBSERVATION not in plain and plain.count(PoseKind.DELIVERY) == 3


def test_heading_rule_faces_the_next_step():
    here = NavigationStep("N1", PoseKind.CROSSING, 1.0, 1.0, heading=Heading.TOWARDS_NEXT)
    there = NavigationStep("N2", PoseKind.CROSSING, 1.0, 3.0)
    assert heading_towards(here, there) == pytest.approx(math.pi / 2)
    assert here.label == "N1"
    again = NavigationStep("N1", PoseKind.CROSSING, 1.0, 1.0, 0.3, Heading.REORIENTED)
    assert again.label == "~N1"
    assert heading_towards(again, NavigationStep("X", PoseKind.PICKUP)) == 0.3  # unresolved
    assert heading_towards(again, None) == 0.3


def test_pick_approach_faces_the_nearest_edge_and_steps_in_near_a_wall():
    red = pick_approach(TABLE, 7.52, -2.66, open_room)
    assert nearest_side(TABLE, 7.52, -2.66) == "north"
    assert (red.x, red.y) == pytest.approx((7.52, -2.983 + 0.4565 + 0.53))
    assert red.yaw == pytest.approx(-math.pi / 2)
    green = pick_approach(TABLE, 7.77, -3.34, open_room)
    assert green.yaw == pytest.approx(math.pi / 2) and green.y < TABLE.y - TABLE.half

    def west_wall(x, y):
        return x - 6.415

    west = pick_approach(TABLE, 7.40, -2.9, west_wall)
    assert nearest_side(TABLE, 7.40, -2.9) == "west"
    stand_off = TABLE.x - TABLE.half - west.x
    assert TABLE.stand_off_min <= stand_off < TABLE.stand_off  # stepped in, off the wall
    assert west.clearance >= TABLE.wall_clearance
    assert west.yaw == pytest.approx(0.0)


def test_side_routes_pass_the_corners_in_between():
    assert side_route("north", "north") == []
    assert side_route("north", "east") == ["northeast"]
    assert side_route("north", "south") == ["northeast", "southeast"]
    assert side_route("south", "north") == ["southeast", "northeast"]
    assert side_route("north", "west") == ["northwest"]
    assert side_route("east", "west") == ["northeast", "northwest"]
    assert side_route("west", "east") == ["northwest", "northeast"]


def test_corner_pose_keeps_off_walls():
    x, y = corner_pose(TABLE, "northeast", open_room)
    assert (x, y) == pytest.approx((7.825 + 0.4565 + 0.65, -2.983 + 0.4565 + 0.65))
    x, _ = corner_pose(TABLE, "southwest", lambda x, y: x - 6.415)
    assert x - 6.415 >= TABLE.wall_clearance - 1e-9 and x < TABLE.x - TABLE.half


def test_docking_pose_takes_the_free_side():
    # A wall 0.6 m north of the table and a neighbour west: the pose is south-east-ish.
    def wall(x, y):
        return 0.6 - y

    poses = delivery_approaches((0.0, 0.0), 0.75, [(-1.0, 0.0, 0.21)], wall)
    best = poses[0]
    assert math.hypot(best.x, best.y) == pytest.approx(0.75)
    assert best.y < 0 and best.x >= -1e-9
    assert math.atan2(-best.y, -best.x) == pytest.approx(best.yaw)  # faces the table
    assert [p.clearance for p in poses] == sorted((p.clearance for p in poses), reverse=True)


def test_table_candidates_gate_the_radius_and_merge_views():
    settings = TablesSettings()
    circles = [
        Circle(10.6, -0.35, 0.205), Circle(10.62, -0.36, 0.215),  # one table, two headings
        Circle(11.83, -3.07, 0.15),  # a cone fitted small: out
        Circle(12.6, -0.35, 0.30),  # too big
        Circle(11.6, -0.35, 0.212),
    ]  # fmt: skip
    found = table_candidates(circles, settings)
    assert len(found) == 2
    assert (found[0].x, found[0].y) == pytest.approx((10.61, -0.355))


def test_too_few_candidates_let_in_a_far_tables_looser_fit_and_the_cone_alike():
    settings = TablesSettings()
    circles = [
        Circle(11.58, -1.23, 0.209), Circle(10.88, 0.72, 0.213),
        Circle(12.03, 1.21, 0.233),  # a far table: its fit is off
        Circle(11.83, -3.07, 0.182),  # the cone: its colour tells it apart
        Circle(12.6, -2.0, 0.30),  # still too big
    ]  # fmt: skip
    assert len(table_candidates(circles, settings)) == 2
    assert len(table_candidates(circles, settings, needed=2)) == 2  # enough: strict
    loose = table_candidates(circles, settings, needed=3)
    assert [(c.x, c.y) for c in loose] == [
        (11.58, -1.23), (10.88, 0.72), (12.03, 1.21), (11.83, -3.07)
    ]  # fmt: skip


def test_projection_of_points_ahead_and_behind():
    k = np.array([[522.19, 0, 320.0], [0, 522.19, 240.0], [0, 0, 1]])
    pixels = project(np.array([[0.0, 0.0, 2.0], [0.5, -0.25, 1.0], [0.0, 0.0, -1.0]]), k)
    assert pixels[0] == pytest.approx([320, 240])
    assert pixels[1] == pytest.approx([320 + 261.095, 240 - 130.5475])
    assert np.all(np.isnan(pixels[2]))


def image_with(patches: dict[tuple[int, int], str]) -> np.ndarray:
    image = np.full((480, 640, 3), 230, np.uint8)  # a pale wall
    for (u, v), colour in patches.items():
        cv2.rectangle(image, (u - 20, v - 40), (u + 20, v + 40), RGB[colour], -1)
    return image


@pytest.mark.parametrize("colour", ["red", "green", "blue"])
def test_colour_fractions_tell_the_tables_apart(colour):
    image = image_with({(320, 240): colour})
    fractions = colour_fractions(image, np.array([[320.0, 240.0]]), TablesSettings())
    assert fractions[colour] == pytest.approx(1.0)
    assert all(f == 0.0 for c, f in fractions.items() if c != colour)
    wood = colour_fractions(
        image_with({(320, 240): "wood"}), np.array([[320, 240]]), TablesSettings()
    )
    assert max(wood.values()) == 0.0  # a cone is no delivery table
    outside = colour_fractions(
        image, np.array([[np.nan, np.nan], [700.0, 240.0]]), TablesSettings()
    )
    assert max(outside.values()) == 0.0


def test_one_to_one_assignment_with_an_extra_and_a_missing_circle():
    scores = [
        {"red": 0.9, "green": 0.0, "blue": 0.0},
        {"red": 0.0, "green": 0.0, "blue": 0.0},  # an extra circle: a cone
        {"red": 0.6, "green": 0.1, "blue": 0.8},  # bluish, some red in the patch
        {"red": 0.0, "green": 0.95, "blue": 0.0},
    ]
    assert assign_colours(scores, COLOURS, 0.5) == {"red": 0, "blue": 2, "green": 3}
    with pytest.raises(DeliveryTablesError, match=r"2 delivery table\(s\) found by the laser, 3"):
        assign_colours(scores[:2], COLOURS, 0.5)
    with pytest.raises(DeliveryTablesError, match="unsure of the colours: green"):
        assign_colours(scores[:3], COLOURS, 0.5)


def test_a_table_whose_colour_was_told_is_not_looked_at_again():
    """bench_routine seed 2: with the red table hidden, each new scan asked the colours again
    and the base turned to the green and blue tables (and a cone) three times (2-3 s a turn).
    A colour told stays told for a table at the same place; the others are looked at (the
    head and the turn here raise LookedError)."""

    class LookedError(Exception):
        pass

    class Head:
        def look_at(self, *args, **kwargs):
            raise LookedError

    def turn_to(yaw):
        raise LookedError

    robot = [(11.0, -2.8, math.pi / 2)]
    detector = DeliveryTablesDetector(
        Head(), None, TablesSettings(), COLOURS, turn_to, robot_pose=lambda: robot[0]
    )
    told = {"red": (12.24, 0.51), "green": (12.98, -2.36), "blue": (11.44, -1.66)}
    elsewhere = (12.3, -1.9)  # the spots the looks were made from
    for colour, (x, y) in told.items():
        fractions = {c: float(c == colour) for c in COLOURS}
        detector.looks.record(Circle(x, y, 0.21), elsewhere, fractions)
    circles = [Circle(x + 0.03, y - 0.02, 0.208) for x, y in told.values()]
    found = detector.detect(circles)
    assert {c: (round(t.x - 0.03, 2), round(t.y + 0.02, 2)) for c, t in found.items()} == told
    with pytest.raises(LookedError):  # a table never looked at is
        detector.detect([Circle(10.0, -1.0, 0.21), *circles[1:]])
    # A look that told nothing (a cone) is not made again from the same spot; from another
    # spot (the robot moved) it is.
    cone = Circle(10.0, -1.0, 0.21)
    detector.looks.record(cone, (11.1, -2.7), dict.fromkeys(COLOURS, 0.0))
    with pytest.raises(DeliveryTablesError, match="unsure"):
        detector.detect([cone, *circles[1:]])  # no look: the cone is still unsure
    robot[0] = (12.3, -1.9, math.pi / 2)
    with pytest.raises(LookedError):
        detector.detect([cone, *circles[1:]])


def test_the_colours_told_by_the_tables_in_view_leave_a_circle_behind_unlooked_at():
    """Observation CI log: a cone behind the robot fitted at r 0.230 joined the candidates;
    facing it (turn, two looks, turn back) cost 8 s though the three in view were sure."""
    circles = [Circle(10.59, -0.35, 0.21), Circle(11.59, -0.35, 0.21), Circle(12.59, -0.35, 0.21)]
    circles.append(Circle(11.82, -3.12, 0.23))
    offsets = [0.6, 0.1, -0.4, -1.94]  # the cone beyond the head's reach (1.1)
    paint = {10.59: "red", 11.59: "green", 12.59: "blue"}
    looked = []

    def look(circle):
        looked.append(circle.x)
        return {c: float(paint.get(circle.x) == c) for c in COLOURS}

    assignment = tell_colours(circles, offsets, look, COLOURS, 0.5, 1.1)
    assert {c: circles[i].x for c, i in assignment.items()} == {v: k for k, v in paint.items()}
    assert looked == [12.59, 11.59, 10.59]  # in bearing order; the cone never
    # One in view unsure (a bad image): the circle behind is looked at too, then it raises.
    paint[11.59] = "none"
    looked.clear()
    with pytest.raises(DeliveryTablesError, match="unsure"):
        tell_colours(circles, offsets, look, COLOURS, 0.5, 1.1)
    assert looked == [12.59, 11.59, 10.59, 11.82]


def test_the_default_delivery_tables_are_the_configured_centres_with_the_rooms_radius():
    config = RoutineConfig.from_config(CONFIG, ROOM)
    tables = delivery_tables(config.default_tables, config.table_radius)
    assert sorted(tables) == ["blue", "green", "red"]
    for colour, table in tables.items():
        assert table.colour == colour
        assert table.centre == config.default_tables[colour]
        assert table.disc == (*config.default_tables[colour], config.table_radius)
