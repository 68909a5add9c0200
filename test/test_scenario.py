"""Scenario files and randomized scenes: valid, reproducible, different, and bad input named."""

import math
import re

import pytest
import yaml

from sim_bridge.scenario import (
    OBJECT_GAP,
    REACH_FROM_EDGE,
    SCENARIO_DIR,
    TABLE_SURFACE_GAP,
    TABLE_WALL_CLEARANCE,
    ScenarioError,
    footprint_radius,
    load_room,
    load_scenario,
)
from tiago_routine.models.object_catalog import load_catalog

CATALOG, ROOM = load_catalog(), load_room()


def test_default_scenario_is_the_world_of_the_facts():
    scenario = load_scenario()
    assert scenario.pick_table == (7.825, -2.983)
    assert scenario.object(3).x == pytest.approx(7.52)
    assert scenario.table_of("green").x == pytest.approx(11.587)
    assert (scenario.robot.x, scenario.robot.y, scenario.robot.yaw) == (0.0, 0.0, 0.0)
    assert scenario.seed is None


def test_the_blocked_pick_scene_has_a_cone_on_the_cubes_north_poses_only():
    from tiago_routine.operations.approach_poses import PickTable, pick_approach, pick_approaches
    from tiago_routine.util.navigation_config import load_navigation_config

    default, blocked = load_scenario(), load_scenario("blocked_pick")
    assert blocked.objects == default.objects and blocked.cones[:2] == default.cones
    (cone,) = blocked.cones[2:]
    navigation = load_navigation_config()
    near = navigation["robot"]["radius"] + navigation["costmap"]["goal_margin"]  # refused nearer
    table = PickTable(*default.pick_table, ROOM.table_half)
    cube = default.object(3)

    def gap(pose) -> float:
        return math.dist((pose.x, pose.y), cone) - ROOM.cone["radius"]

    def walls(x, y):
        return 10.0

    assert all(gap(p) < near for p in pick_approaches(table, cube.x, cube.y, walls, side="north"))
    assert all(gap(p) > near for p in pick_approaches(table, cube.x, cube.y, walls, side="west"))
    assert gap(pick_approach(table, table.x, table.y, walls, "north")) > near  # the survey's


def test_the_slipping_scene_is_the_default_one_with_one_slipping_grasp():
    default, slipping = load_scenario(), load_scenario("slipping")
    assert (default.slipping_grasps, slipping.slipping_grasps) == (0, 1)
    assert slipping.objects == default.objects
    assert slipping.delivery_tables == default.delivery_tables
    assert (slipping.pick_table, slipping.cones) == (default.pick_table, default.cones)


def test_seeds_0_to_99_are_valid_and_all_different():
    scenes = [load_scenario(seed=seed) for seed in range(100)]
    signatures = set()
    table_x, table_y = scenes[0].pick_table
    half = ROOM.table_half
    radius = ROOM.delivery_table["radius"]
    for scene in scenes:
        signatures.add(tuple((round(o.x, 4), round(o.y, 4)) for o in scene.objects))
        assert sorted(t.colour for t in scene.delivery_tables) == ["blue", "green", "red"]
        for i, first in enumerate(scene.objects):
            for second in scene.objects[i + 1 :]:
                gap = (
                    math.hypot(first.x - second.x, first.y - second.y)
                    - footprint_radius(CATALOG[first.id])
                    - footprint_radius(CATALOG[second.id])
                )
                assert gap >= OBJECT_GAP - 1e-9, f"{scene.name}: {first.id}/{second.id} too close"
        for placed in scene.objects:
            if CATALOG[placed.id].is_pickable:
                edge = half - max(abs(placed.x - table_x), abs(placed.y - table_y))
                assert edge <= REACH_FROM_EDGE + 1e-9, f"{scene.name}: {placed.id} out of reach"
        for i, table in enumerate(scene.delivery_tables):
            assert ROOM.wall_clearance(table.x, table.y) - radius >= TABLE_WALL_CLEARANCE - 1e-9
            assert table.x > ROOM.delivery_area["x"][0]
            for other in scene.delivery_tables[i + 1 :]:
                gap = math.hypot(table.x - other.x, table.y - other.y) - 2 * radius
                assert gap >= TABLE_SURFACE_GAP - 1e-9
    assert len(signatures) == 100
    assert len({tuple(t.colour for t in s.delivery_tables) for s in scenes}) == 6


def test_same_seed_same_scene():
    assert load_scenario(seed=5) == load_scenario(seed=5)
    assert load_scenario(seed=5) != load_scenario(seed=6)


def _write(tmp_path, change):
    data = yaml.safe_load((SCENARIO_DIR / "default.yaml").read_text())
    change(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _set(path, value):
    def change(data):
        target = data
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return change


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (_set(("objects", 0, "x"), 7.52), "objects 1 and 3 overlap"),
        (_set(("objects", 1, "y"), -1.0), r"object 2 \(green_triangle\) .* is not on the pick-up"),
        (_set(("delivery_tables", 0, "colour"), "purple"), "colour 'purple' is not one of"),
        (_set(("objects", 6, "id"), 9), r"object id 9 is not one of \(1, 2, 3, 4, 5, 6, 7\)"),
        (lambda data: data["objects"][2].pop("x"), r"objects\[2\]: missing field\(s\) \['x'\]"),
        (lambda data: data.pop("robot"), r"missing field\(s\) \['robot'\]"),
        (lambda data: data["objects"].pop(0), r"the objects \[1\] to deliver are missing"),
        (_set(("delivery_tables", 1, "colour"), "red"), "one delivery table of each colour"),
        (_set(("delivery_tables", 0, "y"), -4.92), "red delivery table .* is inside a wall"),
    ],
)
def test_invalid_scenarios_name_the_offending_entry(tmp_path, change, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(_write(tmp_path, change))


def test_unknown_scenario_file_lists_the_known_ones():
    known = sorted(path.stem for path in SCENARIO_DIR.glob("*.yaml"))
    assert {"default", "occluded", "slipping", "blocked_pick"} <= set(known)
    with pytest.raises(ScenarioError, match=re.escape(f"known scenarios: {known}")):
        load_scenario("nowhere")


def test_seed_in_the_file_randomizes(tmp_path):
    path = _write(tmp_path, _set(("seed",), 11))
    assert load_scenario(path) == load_scenario(seed=11)
