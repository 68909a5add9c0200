"""Collision objects from what the sensors found (the original's planning-scene building):
each detection as its shape slightly enlarged, the pick-up table's top as a slab under them
(centred on the table's column the laser sees), the delivery table as a cylinder found in the
laser scan, and whatever else the laser sees within the arm's reach (walls, cones) as columns.
Furniture sizes are known (config/room.yaml), not where it stands. All in base_footprint.
No ROS."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial.transform import Rotation

from tiago_routine.errors import TiagoRoutineError
from tiago_routine.models.object_catalog import ObjectCatalog, ObjectSpec
from tiago_routine.models.planning_scene import CollisionObject
from tiago_routine.operations.grasps import Pose
from tiago_routine.operations.obstacles_detector import clusters
from tiago_routine.util.circle import Circle, fit_circle

PICK_TABLE, DELIVERY_TABLE = "pick_table", "delivery_table"
RADIUS_TOLERANCE = 0.05  # m: a delivery table's fitted radius may differ this much
COLUMN_WIDTH_TOLERANCE = 0.03  # m: a cluster this much wider than the column's diagonal is not it


class SceneError(TiagoRoutineError):
    """The scene cannot be built (no detections, no table in the scan)."""


@dataclass(frozen=True)
class SceneSettings:
    padding: float = 0.01
    table_thickness: float = 0.06
    table_margin: float = 0.3
    delivery_padding: float = 0.03
    laser_search: tuple[float, float] = (0.3, 1.5)
    laser_reach: float = 1.3
    laser_spacing: float = 0.05
    laser_height: float = 1.5
    depth_band: tuple[float, float] = (0.015, 0.4)
    depth_cell: float = 0.03
    depth_clearance: float = 0.01
    depth_layer: float = 0.02
    depth_views: tuple[tuple[float, float], ...] = ()  # (x, y) base_footprint
    depth_body_cell: float = 0.01
    depth_self_radius: float = 0.4
    depth_self_padding: float = 0.03
    depth_stride: int = 2

    @classmethod
    def from_config(cls, config: dict) -> SceneSettings:
        values = dict(config)
        for key in ("laser_search", "depth_band"):
            if key in values:
                values[key] = tuple(values[key])
        if "depth_views" in values:
            values["depth_views"] = tuple((float(x), float(y)) for x, y in values["depth_views"])
        return cls(**values)


@dataclass(frozen=True)
class Detection:
    """A detected object or obstacle: tag id and its centre's pose in base_footprint."""

    id: int
    pose: Pose


def object_name(spec: ObjectSpec) -> str:
    return spec.name


def collision_object(spec: ObjectSpec, pose: Pose, padding: float) -> CollisionObject:
    """The shape as MoveIt users model it: hexagons as cylinders, the cube and the triangle as
    boxes (the triangle's bounding box), ``padding`` larger."""
    quaternion = _wxyz(pose.rotation)
    dims = spec.dimensions
    if spec.shape == "hexagonal_prism":
        shape, size = "cylinder", (float(dims["circumradius"]), spec.height / 2)
    elif spec.shape == "box":
        shape, size = "box", tuple(float(v) / 2 for v in dims["size"])
    elif spec.shape == "triangular_prism":
        shape = "box"
        size = (float(dims["length"]) / 2, float(dims["base"]) / 2, float(dims["height"]) / 2)
    else:
        raise SceneError(f"{spec.name}: no collision shape for {spec.shape!r}")
    return CollisionObject(object_name(spec), shape, size, tuple(pose.position), quaternion).padded(
        padding
    )


def table_top_height(detections: list[Detection], catalog: ObjectCatalog) -> float:
    """The table top under the detections: the median of their bottoms."""
    if not detections:
        raise SceneError("no detections: the pick-up table cannot be placed")
    return float(np.median([d.pose.position[2] - catalog[d.id].height / 2 for d in detections]))


def _clusters_ahead(points: np.ndarray, settings: SceneSettings, gap: float, minimum: int):
    """The scan's clusters (base frame, scan order) in front of the robot within the search
    band, each with at least ``minimum`` points."""
    points = np.asarray(points, float)
    distance = np.linalg.norm(points, axis=1)
    near, far = settings.laser_search
    inside = (distance > near) & (distance < far) & (points[:, 0] > 0)
    yield from clusters(points, gap, inside, minimum)


def find_table_column(
    points: np.ndarray, column_size: float, settings: SceneSettings, gap: float = 0.05
) -> np.ndarray | None:
    """The pick-up table's centre (x, y) from its single column in the laser scan (base
    frame, scan order): the nearest cluster no wider than the column, in front, within the
    search band; None if there is none."""
    best = None
    for cluster in _clusters_ahead(points, settings, gap, 2):
        width = float(np.max(np.linalg.norm(cluster[:, None] - cluster[None], axis=2)))
        if width > column_size * math.sqrt(2) + COLUMN_WIDTH_TOLERANCE:
            continue
        seen = cluster.mean(axis=0)
        # The laser sees the column's near faces: its centre lies half a side further on.
        centre = seen + seen / np.linalg.norm(seen) * column_size / 2
        if best is None or np.linalg.norm(centre) < np.linalg.norm(best):
            best = centre
    return best


def table_disc(
    table_centre: np.ndarray, top: float, table_size: float, settings: SceneSettings
) -> CollisionObject:
    """The pick-up table's top as the slab that holds the square top at any yaw, around the
    centre of its column (seen by the laser), ``table_thickness`` thick under ``top``, and
    ``padding`` larger on every side, the top too (a free-space plan skimming the bare top by
    the planner's few mm of clearance brushed it with a finger on the way)."""
    return CollisionObject(
        PICK_TABLE,
        "cylinder",
        (table_size / math.sqrt(2) + settings.padding, settings.table_thickness / 2),
        (float(table_centre[0]), float(table_centre[1]), _slab_centre(top, settings)),
    )


def table_slab(
    table_centre: np.ndarray,
    top: float,
    table_size: float,
    settings: SceneSettings,
    yaw: float | None = None,
) -> CollisionObject:
    """The pick-up table's top: the square itself when its ``yaw`` in the base frame is known
    (the map's, less the robot's heading), padded as ``table_disc``; else that disc, whose
    rim at the middle of a side is 0.19 m nearer the robot than the real edge (the straight
    line home -> safe pose crossed it at every pick-up pose)."""
    if yaw is None:
        return table_disc(table_centre, top, table_size, settings)
    half = table_size / 2 + settings.padding
    return CollisionObject(
        PICK_TABLE,
        "box",
        (half, half, settings.table_thickness / 2),
        (float(table_centre[0]), float(table_centre[1]), _slab_centre(top, settings)),
        (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)),
    )


def _slab_centre(top: float, settings: SceneSettings) -> float:
    return top + settings.padding - settings.table_thickness / 2


def pick_scene(
    detections: list[Detection],
    catalog: ObjectCatalog,
    settings: SceneSettings,
    table_centre: np.ndarray | None = None,
    table_size: float = 0.913,
    table_yaw: float | None = None,
) -> list[CollisionObject]:
    """Every detection's collision object and the table's top as a slab ``table_thickness``
    thick under their bottoms (the arm may pass beneath it).

    With the table's centre (its column, seen by the laser) the slab is ``table_slab``: the
    square at ``table_yaw``, or without it the disc that holds the square at any yaw.
    Without the centre, a box ``table_margin`` beyond the outermost detections."""
    top = table_top_height(detections, catalog)
    objects = [collision_object(catalog[d.id], d.pose, settings.padding) for d in detections]
    z = _slab_centre(top, settings)
    if table_centre is not None:
        return [*objects, table_slab(table_centre, top, table_size, settings, table_yaw)]
    xy = np.array([d.pose.position[:2] for d in detections])
    low, high = xy.min(axis=0) - settings.table_margin, xy.max(axis=0) + settings.table_margin
    centre = np.concatenate([(low + high) / 2, [z]])
    half = np.concatenate([(high - low) / 2, [settings.table_thickness / 2]])
    objects.append(CollisionObject(PICK_TABLE, "box", tuple(half), tuple(centre)))
    return objects


def laser_obstacles(
    points: np.ndarray, settings: SceneSettings, tables: list[CollisionObject] = ()
) -> list[CollisionObject]:
    """What the laser sees within ``laser_reach`` (walls, cones: nothing the detections give)
    as columns from the floor to ``laser_height``, one per ``laser_spacing`` along the scan,
    each that wide in radius, so that they overlap into a fence on the side facing the robot.
    Points under a table of the scene (a column, a pedestal: modelled by the table's own
    shape) are left to it. Without them a planner's detour can swing the arm into a cone."""
    points = np.asarray(points, float).reshape(-1, 2)
    points = points[np.linalg.norm(points, axis=1) <= settings.laser_reach]
    for table in tables:
        reach = table.size[0] if table.shape == "cylinder" else math.hypot(*table.size[:2])
        offset = points - np.asarray(table.position[:2])
        points = points[np.linalg.norm(offset, axis=1) > reach + settings.laser_spacing]
    kept: list[np.ndarray] = []
    for point in points:
        if not kept or np.linalg.norm(point - kept[-1]) >= settings.laser_spacing:
            kept.append(point)
    half = settings.laser_height / 2
    return [
        CollisionObject(
            f"laser_{k}", "cylinder", (settings.laser_spacing, half), (float(x), float(y), half)
        )
        for k, (x, y) in enumerate(kept)
    ]


def label_bodies(xy: np.ndarray, cell: float) -> np.ndarray:
    """A body label for each of the (N, 2) points: those connected on a ``cell`` grid (its
    eight neighbours) are one body."""
    grid = np.floor(np.asarray(xy, float) / cell).astype(int)
    grid -= grid.min(axis=0)
    occupied = np.zeros(grid.max(axis=0) + 1, bool)
    occupied[grid[:, 0], grid[:, 1]] = True
    bodies, _ = ndimage.label(occupied, structure=np.ones((3, 3)))
    return bodies[grid[:, 0], grid[:, 1]]


def find_delivery_tables(
    points: np.ndarray, radius: float, settings: SceneSettings, gap: float = 0.1
) -> list[Circle]:
    """The circles of about ``radius`` among the laser points (base_footprint, scan order)
    within the search band in front of the robot, the one most nearly straight ahead first
    (the table to place on: Node A stands facing it; a neighbour may be nearer, beside)."""
    found = []
    for cluster in _clusters_ahead(points, settings, gap, 5):
        circle = fit_circle(cluster)
        if abs(circle.radius - radius) <= RADIUS_TOLERANCE and circle.rms <= 0.02:
            found.append(circle)
    if not found:
        near, far = settings.laser_search
        raise SceneError(
            f"no delivery table (r {radius:.2f} m) in the scan between {near} and {far} m ahead"
        )
    return sorted(found, key=lambda c: abs(math.atan2(c.y, c.x)))


def delivery_scene(
    circle: Circle, radius: float, height: float, padding: float, name: str = DELIVERY_TABLE
) -> CollisionObject:
    """A delivery table as a cylinder from the floor to its top (its known radius, at the
    centre the laser found)."""
    return CollisionObject(
        name, "cylinder", (radius + padding, height / 2), (circle.x, circle.y, height / 2)
    )


def _wxyz(rotation: np.ndarray) -> tuple[float, float, float, float]:
    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return (float(w), float(x), float(y), float(z))
