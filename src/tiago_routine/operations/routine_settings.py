"""The routine's settings (config/routine.yaml and the room's sizes), read once. No ROS."""

from __future__ import annotations

import math
from dataclasses import dataclass

from tiago_routine.operations.approach_poses import PickTable


@dataclass(frozen=True)
class RoutineConfig:
    corridor_exit: tuple[float, float, float]  # x, y, yaw (rad)
    table: PickTable
    first_side: str
    observation: list[tuple[float, float, float]]
    observation_alternatives: list[tuple[float, float]]  # positions: the yaw is kept
    delivery_stand_off: float
    delivery_attempts: int
    default_tables: dict[str, tuple[float, float]]
    table_radius: float
    cone_radius: float
    pick_attempts: int
    pick_view_radius: float  # m round the target: the tags a pick-up pose's look must find
    pass_radius: float  # m: a waypoint counts as passed this near (the way on clear)

    @classmethod
    def from_config(cls, config: dict, room: dict) -> RoutineConfig:
        def pose(values) -> tuple[float, float, float]:
            return float(values[0]), float(values[1]), math.radians(float(values[2]))

        table = config["pick_table"]
        return cls(
            corridor_exit=pose(config["crossing"]["corridor_exit"]),
            table=PickTable(
                float(table["centre"][0]),
                float(table["centre"][1]),
                float(room["pick_table"]["top_size"][0]) / 2,
                float(table["stand_off"]),
                float(table["stand_off_min"]),
                float(table["wall_clearance"]),
                float(table["crossing_offset"]),
                float(table["reach_depth"]),
            ),
            first_side=str(table["first_side"]),
            observation=[pose(p) for p in config["observation"]["poses"]],
            observation_alternatives=[
                (float(x), float(y)) for x, y in config["observation"]["alternatives"]
            ],
            delivery_stand_off=float(config["delivery"]["stand_off"]),
            delivery_attempts=int(config["delivery"]["attempts"]),
            default_tables={
                c: (float(x), float(y))
                for c, (x, y) in config["delivery"]["default_tables"].items()
            },
            table_radius=float(room["delivery_table"]["radius"]),
            cone_radius=float(room["cone"]["radius"]),
            pick_attempts=int(config["recovery"]["pick_attempts"]),
            pick_view_radius=float(table["view_radius"]),
            pass_radius=float(config["crossing"]["pass_radius"]),
        )
