"""The stand poses the routine should reach, from the scenario's ground truth.

The routine finds objects and tables with its sensors and computes its approaches with
``operations.approach_poses``; these apply the same rules, with the same settings
(config/routine.yaml), to the true poses, so that a test can check where the robot went.
"""

from __future__ import annotations

import functools

import yaml

from sim_bridge.scenario import Room, Scenario
from tiago_routine.operations import approach_poses
from tiago_routine.operations.routine_settings import RoutineConfig
from tiago_routine.util.paths import config_file


@functools.cache
def routine_config() -> RoutineConfig:
    """The routine's settings as Node A reads them."""
    return RoutineConfig.from_config(
        yaml.safe_load(config_file("routine.yaml").read_text()),
        yaml.safe_load(config_file("room.yaml").read_text()),
    )


def pick_approach(
    scenario: Scenario, room: Room, tag_id: int, stand_off: float | None = None
) -> tuple[float, float, float]:
    """(x, y, yaw) outside the table edge nearest object ``tag_id``, facing it: randomized
    scenes keep every pickable object within reach of that edge, with a free lane to it. With
    a wall close behind, the robot stands nearer the table (down to the routine's
    ``stand_off_min``). ``stand_off``: the routine's unless given."""
    table = routine_config().table
    table = approach_poses.PickTable(
        *scenario.pick_table,
        room.table_half,
        table.stand_off if stand_off is None else stand_off,
        table.stand_off_min,
        table.wall_clearance,
    )
    placed = next(o for o in scenario.objects if o.id == tag_id)
    pose = approach_poses.pick_approach(table, placed.x, placed.y, room.wall_clearance)
    return pose.x, pose.y, pose.yaw


def delivery_approach(
    scenario: Scenario, room: Room, colour: str, stand_off: float | None = None
) -> tuple[float, float, float]:
    """(x, y, yaw) ``stand_off`` (the routine's unless given) from the delivery table of
    ``colour``, facing it, on the side (of eight) farthest from walls, the other tables and
    the cones."""
    if stand_off is None:
        stand_off = routine_config().delivery_stand_off
    table = next(t for t in scenario.delivery_tables if t.colour == colour)
    table_radius, cone_radius = room.delivery_table["radius"], room.cone["radius"]
    others = [(t.x, t.y, table_radius) for t in scenario.delivery_tables if t is not table]
    others += [(x, y, cone_radius) for x, y in scenario.cones]
    best = approach_poses.delivery_approaches(
        (table.x, table.y), stand_off, others, room.wall_clearance
    )[0]
    return best.x, best.y, best.yaw


def pick_view_ids(scenario: Scenario, tag_id: int) -> list[int]:
    """The ids Node A asks Node B to find at ``tag_id``'s pick-up pose: the target and the
    tags within the routine's ``pick_view_radius`` of it (true positions), so that a
    detection sweeps the head only as far as the routine's would."""
    target = next(o for o in scenario.objects if o.id == tag_id)
    radius = routine_config().pick_view_radius
    near = [
        o.id
        for o in scenario.objects
        if o.id != tag_id and (o.x - target.x) ** 2 + (o.y - target.y) ** 2 <= radius**2
    ]
    return [tag_id, *sorted(near)]
