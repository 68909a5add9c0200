"""Where the robot stands to pick or place (map frame, pure geometry).

- A pick-up pose stands outside the pick-up table's edge nearest the object, facing the table,
  in line with the object (the arm reaches it square-on); nearer the table when a wall close
  behind leaves no room. An object near a corner can also be picked from the other edge near it
  (when something stands on the first side's poses).
- Going from one side of the table to another, the route passes the corners in between through
  crossing poses (the original's navigation tree did): driving round a corner, the table top
  (which only the depth camera sees) stays out of view.
- A delivery pose stands ``stand_off`` from a delivery table's centre, facing it, on whichever
  of eight sides leaves most room to walls, the other tables and the cones. (The original put it
  on the line from where the robot stood, which can fall on a wall or another table.)
``wall_clearance(x, y)`` is the distance to the nearest wall's surface (from the map).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

WallClearance = Callable[[float, float], float]
SIDES = ("north", "east", "south", "west")  # clockwise
NORMALS = {"north": (0.0, 1.0), "east": (1.0, 0.0), "south": (0.0, -1.0), "west": (-1.0, 0.0)}
STAND_OFF_STEPS = 9  # stand-offs tried from the preferred to the smallest
SEGMENT_STEP = 0.02  # m between the points table_distance checks


PICK_SHIFT = 0.1  # m along the edge from in line with an object that the arm still reaches


@dataclass(frozen=True)
class Approach:
    x: float
    y: float
    yaw: float  # rad
    clearance: float = math.inf  # to the nearest wall or obstacle surface


@dataclass(frozen=True)
class PickTable:
    """The pick-up table's centre and half edge (m), and how the robot stands at it."""

    x: float
    y: float
    half: float
    stand_off: float = 0.53  # from the edge to the robot's centre
    stand_off_min: float = 0.45
    wall_clearance: float = 0.45  # the robot's centre from a wall (navigation's lethal radius)
    crossing_offset: float = 0.65  # crossing poses this far beyond the edges
    reach_depth: float = 0.2  # how far in from an edge the arm picks from that side


def edge_depth(table: PickTable, x: float, y: float, side: str) -> float:
    """How far the point (x, y) lies in from the edge of ``side``."""
    nx, ny = NORMALS[side]
    return table.half - (nx * (x - table.x) + ny * (y - table.y))


def nearest_side(table: PickTable, x: float, y: float) -> str:
    """The side of the table whose edge is nearest the point (x, y)."""
    return min(SIDES, key=lambda side: edge_depth(table, x, y, side))


def pick_sides(table: PickTable, x: float, y: float) -> list[str]:
    """The sides to pick the object at (x, y) from: the nearest edge's, then any other edge
    within the arm's ``reach_depth``, nearest first."""
    nearest = nearest_side(table, x, y)
    others = sorted(
        (s for s in SIDES if s != nearest and edge_depth(table, x, y, s) <= table.reach_depth),
        key=lambda side: edge_depth(table, x, y, side),
    )
    return [nearest, *others]


def pick_approach(
    table: PickTable, x: float, y: float, wall_clearance: WallClearance, side: str | None = None
) -> Approach:
    """Outside ``side`` (default: the edge nearest the object at (x, y)), in line with the
    object, facing the table; the stand-off shrinks to ``stand_off_min`` while the pose is too
    near a wall."""
    side = side or nearest_side(table, x, y)
    nx, ny = NORMALS[side]
    pose = None
    for offset in np.linspace(table.stand_off, table.stand_off_min, STAND_OFF_STEPS):
        if nx:
            px, py = table.x + nx * (table.half + offset), y
        else:
            px, py = x, table.y + ny * (table.half + offset)
        pose = Approach(float(px), float(py), math.atan2(-ny, -nx), wall_clearance(px, py))
        if pose.clearance >= table.wall_clearance:
            break
    return pose


def pick_approaches(
    table: PickTable,
    x: float,
    y: float,
    wall_clearance: WallClearance,
    shift: float = PICK_SHIFT,
    side: str | None = None,
) -> list[Approach]:
    """``pick_approach`` first, then the same side ``shift`` to either hand along the edge
    (the arm still reaches the object; the pose may be free when the first is not), kept
    within the edge's length."""
    side = side or nearest_side(table, x, y)
    first = pick_approach(table, x, y, wall_clearance, side)
    poses = [first]
    nx, _ = NORMALS[side]
    for delta in (shift, -shift):
        if nx:  # east or west: along y
            along = float(np.clip(y + delta, table.y - table.half, table.y + table.half))
            poses.append(pick_approach(table, x, along, wall_clearance, side))
        else:
            along = float(np.clip(x + delta, table.x - table.half, table.x + table.half))
            poses.append(pick_approach(table, along, y, wall_clearance, side))
    unique = []
    for pose in poses:
        if all(math.hypot(pose.x - u.x, pose.y - u.y) > 1e-3 for u in unique):
            unique.append(pose)
    return unique


def side_route(start: str, end: str, other_way: bool = False) -> list[str]:
    """The corners passed going round the table from side ``start`` to side ``end`` (the
    shorter way; opposite sides go round the east end, where the room is widest; with
    ``other_way`` the way round the table's other end)."""
    i, j = SIDES.index(start), SIDES.index(end)
    steps = (j - i) % 4
    if steps == 0:
        return []
    clockwise = steps == 1 or (steps == 2 and start == "north")
    if steps == 2 and start in ("east", "west"):
        clockwise = start == "west"  # round the north end, the corridor's side
    clockwise ^= other_way
    corners = []
    k = i
    for _ in range(steps if clockwise else 4 - steps):
        nxt = (k + 1) % 4 if clockwise else (k - 1) % 4
        corners.append(_corner(SIDES[k], SIDES[nxt]))
        k = nxt
    return corners


def _corner(a: str, b: str) -> str:
    pair = {a, b}
    return ("north" if "north" in pair else "south") + ("east" if "east" in pair else "west")


def table_distance(table: PickTable, start, end) -> float:
    """The least distance from the segment ``start`` -> ``end`` (x, y) to the table's top
    (its square)."""
    (ax, ay), (bx, by) = start, end
    steps = max(2, int(math.hypot(bx - ax, by - ay) / SEGMENT_STEP) + 1)
    t = np.linspace(0.0, 1.0, steps)
    dx = np.maximum(np.abs(ax + t * (bx - ax) - table.x) - table.half, 0.0)
    dy = np.maximum(np.abs(ay + t * (by - ay) - table.y) - table.half, 0.0)
    return float(np.hypot(dx, dy).min())


def corner_pose(
    table: PickTable, corner: str, wall_clearance: WallClearance
) -> tuple[float, float]:
    """A crossing pose off the table's ``corner`` (e.g. "northeast"): ``crossing_offset``
    beyond both edges, drawn in towards the table while too near a wall."""
    sx = 1.0 if corner.endswith("east") else -1.0
    sy = 1.0 if corner.startswith("north") else -1.0
    for offset in np.linspace(table.crossing_offset, table.stand_off_min, STAND_OFF_STEPS):
        x = table.x + sx * (table.half + offset)
        y = table.y + sy * (table.half + offset)
        if wall_clearance(x, y) >= table.wall_clearance:
            break
    return float(x), float(y)


def delivery_approaches(
    centre: tuple[float, float],
    stand_off: float,
    obstacles: list[tuple[float, float, float]],
    wall_clearance: WallClearance,
    sides: int = 8,
) -> list[Approach]:
    """Poses ``stand_off`` from the table at ``centre``, facing it, best first: by clearance
    to walls and to the surfaces of ``obstacles`` (x, y, radius: the other tables, cones)."""
    poses = []
    for k in range(sides):
        angle = k * math.tau / sides
        x = centre[0] + stand_off * math.cos(angle)
        y = centre[1] + stand_off * math.sin(angle)
        surfaces = [math.hypot(x - ox, y - oy) - r for ox, oy, r in obstacles]
        clearance = min([wall_clearance(x, y), *surfaces])
        poses.append(Approach(x, y, math.remainder(angle + math.pi, math.tau), clearance))
    return sorted(poses, key=lambda p: -p.clearance)
