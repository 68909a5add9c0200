"""What may stand on the pick-up table beyond the detections, from the head's depth frames:
MoveIt's octomap in 2.5-D, with the columns whose foot no frame saw counted as occupied.

The top is divided into columns (``depth_cell`` square), each into layers (``depth_layer``
high) up to the tallest object the table can hold. Everything on the table stands on it, with
no overhang: a column whose foot a frame sees is clear but for the bodies seen in it, and one
whose foot no frame sees (out of every image: the near corners beside the robot, where the
arm swings) may hide anything up to the tallest object. A body no detection explains (a tag
not seen) stands as a box round its points, or to the tallest object's height where no frame
saw above it (an obstacle whose top is out of view). A column behind a surface (an object's
shadow) is left out, as an octomap leaves unknown space. Points on a detection (its depth
edges, a detection's error) or on the robot stay the detection's collision object and the
robot's. Pure: frames in, boxes out.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from tiago_routine.models.planning_scene import CollisionObject
from tiago_routine.operations.manipulation_scene import SceneSettings, label_bodies
from tiago_routine.util.depth_image import DepthFrame


@dataclass(frozen=True)
class TableOccupancy:
    """Boxes standing on the top, and how many columns each cause filled."""

    boxes: list[CollisionObject]
    seen_cells: int  # columns with a body seen in them that no detection explains
    unseen_cells: int  # columns standing to the tallest object: a foot or a body's top unseen


@dataclass(frozen=True)
class _Grid:
    """The columns over the top (their centres in the table's frame) and their layers."""

    table: CollisionObject
    top: float
    cells: np.ndarray  # (C, 2)
    heights: np.ndarray  # (L,) above the top: each layer's centre

    @property
    def rotation(self) -> np.ndarray:
        """The table's frame in base_footprint."""
        return self.table.rotation

    def to_base(self, local: np.ndarray) -> np.ndarray:
        points = local @ self.rotation.T
        points[..., :2] += self.table.position[:2]
        return points

    def standing_box(self, name: str, xy, half: tuple[float, float, float]) -> CollisionObject:
        """A box of half extents ``half`` (along the table's axes) standing on the top at
        ``xy`` (the table's frame)."""
        centre = self.to_base(np.array([xy[0], xy[1], 0.0]))
        centre[2] = self.top + half[2]
        return CollisionObject(
            name, "box", tuple(map(float, half)), tuple(map(float, centre)), self.table.quaternion
        )

    def voxel_of(self, points: np.ndarray, settings: SceneSettings) -> np.ndarray:
        """The flat voxel index of each of (N, 3) points, -1 for those outside the grid."""
        local = (points - [*self.table.position[:2], self.top]) @ self.rotation
        cell, layer = settings.depth_cell, settings.depth_layer
        keys = np.floor(self.cells / cell).astype(int)
        low, size = keys.min(axis=0), np.ptp(keys, axis=0) + 1
        lookup = np.full(size, -1)  # the columns by their place on the grid
        lookup[tuple((keys - low).T)] = np.arange(len(keys))
        key = np.floor(local[:, :2] / cell).astype(int) - low
        on = np.all((key >= 0) & (key < size), axis=1)
        index = np.full(len(points), -1)
        index[on] = lookup[tuple(key[on].T)]
        level = np.rint((local[:, 2] - self.heights[0]) / layer).astype(int)
        level = np.minimum(level, len(self.heights) - 1)
        inside = (index >= 0) & (level >= 0)
        return np.where(inside, index * len(self.heights) + level, -1)


def table_occupancy(
    frames: list[DepthFrame],
    table: CollisionObject,
    detected: list[CollisionObject],
    settings: SceneSettings,
    height: float,
    own: Callable[[np.ndarray], np.ndarray] | None = None,
) -> TableOccupancy:
    """The boxes on ``table`` (the pick-up table's padded slab, base_footprint) that the
    planning scene needs beside ``detected`` (the detections' collision objects), from
    ``frames`` (in base_footprint, taken with the robot still); ``height``: the tallest
    object (m, padded) the top can hold; ``own``: the mask of points on the robot
    (ArmModel.own_points), for an arm left out over the table."""
    grid = _grid(table, settings, height)
    local = np.concatenate(
        [
            np.repeat(grid.cells[:, None, :], len(grid.heights), axis=1),
            np.broadcast_to(grid.heights[None, :, None], (len(grid.cells), len(grid.heights), 1)),
        ],
        axis=-1,
    ).reshape(-1, 3)
    local[:, 2] += grid.top
    voxels = grid.to_base(local)
    ignored = np.hypot(voxels[:, 0], voxels[:, 1]) <= settings.depth_self_radius
    for obj in detected:
        ignored |= obj.padded(settings.depth_clearance).contains(voxels)
    if own is not None:
        ignored |= own(voxels)
    unseen = ~ignored
    seen = []
    for frame in frames:
        unseen &= frame.project(voxels)[0] < 0
        seen.append(_unexplained(frame, grid, detected, settings, own))
    layers = len(grid.heights)
    unseen = unseen.reshape(len(grid.cells), layers)
    unseen[~_certainly_top(grid, settings)] = False
    points = np.vstack(seen)
    voxel = grid.voxel_of(points, settings)
    inside = voxel >= 0
    inside[inside] = ~ignored[voxel[inside]]
    points, column, level = points[inside], voxel[inside] // layers, voxel[inside] % layers
    # A column whose foot no frame saw may hide anything; a body seen in a column may reach
    # higher than seen where no frame saw above it (an obstacle whose top is out of view).
    seen_top = np.full(len(grid.cells), -1)
    np.maximum.at(seen_top, column, level)
    above = np.arange(layers)[None, :] > seen_top[:, None]
    open_columns = unseen[:, 0] | ((seen_top >= 0) & (unseen & above).any(axis=1))
    boxes = _column_boxes(grid, open_columns, settings, height)
    bodies = np.unique(column)
    boxes += _body_boxes(grid, points, column, bodies[~open_columns[bodies]], settings, len(boxes))
    return TableOccupancy(boxes, len(bodies), int(open_columns.sum()))


def _body_boxes(
    grid: _Grid,
    points: np.ndarray,
    column: np.ndarray,
    bodies: np.ndarray,
    settings: SceneSettings,
    first: int,
) -> list[CollisionObject]:
    """A box round the points of each of ``bodies`` (columns seen whole), standing on the
    top, ``padding`` larger (as the detections' shapes)."""
    local = (points - [*grid.table.position[:2], grid.top]) @ grid.rotation
    boxes = []
    for n, c in enumerate(bodies):
        mine = local[column == c]
        low, high = mine.min(axis=0), mine.max(axis=0)
        half = (*((high[:2] - low[:2]) / 2 + settings.padding), (high[2] + settings.padding) / 2)
        boxes.append(grid.standing_box(f"depth_{first + n}", (high[:2] + low[:2]) / 2, half))
    return boxes


def _certainly_top(grid: _Grid, settings: SceneSettings) -> np.ndarray:
    """The columns where the top certainly is: all of a square slab's; of a disc (the table's
    yaw unknown: the disc holds the square at any yaw), its inscribed disc, the rest perhaps
    floor by the robot, where the safe pose's fingers hang."""
    if grid.table.shape == "box":
        return np.ones(len(grid.cells), bool)
    half_side = (grid.table.size[0] - settings.padding) / np.sqrt(2)
    return np.hypot(grid.cells[:, 0], grid.cells[:, 1]) <= half_side


def _grid(table: CollisionObject, settings: SceneSettings, height: float) -> _Grid:
    """The columns whose centres lie over the top, their layers from the depth band's lower
    end up to ``height``."""
    top = table.position[2] + table.size[-1] - settings.padding  # the slab's is padded
    cell, layer, low = settings.depth_cell, settings.depth_layer, settings.depth_band[0]
    reach = table.size[0] - settings.padding  # the top's half side, or the disc's radius
    count = int(np.ceil(reach / cell))
    along = (np.arange(-count, count) + 0.5) * cell
    cells = np.stack(np.meshgrid(along, along, indexing="ij"), -1).reshape(-1, 2)
    heights = low + layer * np.arange(int(np.ceil((height - low) / layer)) + 1)
    grid = _Grid(table, top, cells, np.minimum(heights, height))
    on_top = grid.to_base(np.column_stack([cells, np.full(len(cells), top)]))
    return replace(grid, cells=cells[table.contains(on_top - [0.0, 0.0, settings.padding / 2])])


def _unexplained(
    frame: DepthFrame,
    grid: _Grid,
    detected: list[CollisionObject],
    settings: SceneSettings,
    own: Callable[[np.ndarray], np.ndarray] | None,
) -> np.ndarray:
    """The frame's points over the top, within the depth band, that are neither the robot (its
    own links, anything this near its base) nor a detection: the bodies, connected on a fine
    grid, that touch no detection's shape (so a detection's error leaves no slivers by the
    target, where the fingers go)."""
    points = frame.points()
    low, high = settings.depth_band
    keep = (points[:, 2] > grid.top + low) & (points[:, 2] < grid.top + high)
    keep &= np.hypot(points[:, 0], points[:, 1]) > settings.depth_self_radius
    table = grid.table
    above = (*table.position[:2], grid.top + high / 2)
    keep &= replace(table, size=(*table.size[:-1], high / 2), position=above).contains(points)
    points = points[keep]
    if own is not None and len(points):
        points = points[~own(points)]
    if not len(points) or not detected:
        return points
    body = label_bodies(points[:, :2], settings.depth_body_cell)
    touching = np.zeros(len(points), bool)
    for obj in detected:
        touching |= obj.padded(settings.depth_clearance).contains(points)
    return points[~np.isin(body, body[touching])]


def _column_boxes(
    grid: _Grid, open_columns: np.ndarray, settings: SceneSettings, height: float
) -> list[CollisionObject]:
    """One box per run of neighbouring open columns along the table's x, standing on the top
    up to ``height``, ``padding`` larger to the sides and above."""
    cell, pad = settings.depth_cell, settings.padding
    key = np.rint(grid.cells / cell - 0.5).astype(int)
    runs: list[list[int]] = []
    for k in np.lexsort((key[:, 0], key[:, 1])):  # along x within each y
        if not open_columns[k]:
            continue
        last = runs[-1][-1] if runs else None
        if last is not None and key[k, 1] == key[last, 1] and key[k, 0] == key[last, 0] + 1:
            runs[-1].append(k)
        else:
            runs.append([k])
    boxes = []
    for n, run in enumerate(runs):
        xs = grid.cells[run, 0]
        half = ((xs.max() - xs.min() + cell) / 2 + pad, cell / 2 + pad, (height + pad) / 2)
        boxes.append(
            grid.standing_box(
                f"depth_{n}", ((xs.max() + xs.min()) / 2, grid.cells[run[0], 1]), half
            )
        )
    return boxes
