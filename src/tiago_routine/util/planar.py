"""Planar poses (x, y, yaw): composition, inversion, points and scans through them. The
conversions to and from messages are util.conversions."""

from __future__ import annotations

import math

import numpy as np

from tiago_routine.util.conversions import turned_by_yaw


def compose(a: tuple, b: tuple) -> tuple[float, float, float]:
    """a ∘ b: pose b given in frame a, expressed in a's parent."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (
        a[0] + c * b[0] - s * b[1],
        a[1] + s * b[0] + c * b[1],
        math.remainder(a[2] + b[2], math.tau),
    )


def inverse(a: tuple) -> tuple[float, float, float]:
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], -a[2])


def transform_pose3d(pose: tuple, position, quaternion) -> tuple[tuple, tuple]:
    """A 3-D pose (position, quaternion x y z w) from the frame at planar ``pose`` into its
    parent: the frames share the vertical, so z stays and the rotation turns by the yaw."""
    ((x, y),) = transform_points(pose, np.array([position[:2]]))
    return (float(x), float(y), float(position[2])), turned_by_yaw(pose[2], quaternion)


def transform_points(pose: tuple, points: np.ndarray) -> np.ndarray:
    """(N, 2) points from the frame at ``pose`` into its parent."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    points = np.asarray(points, float).reshape(-1, 2)
    return np.column_stack(
        [
            pose[0] + c * points[:, 0] - s * points[:, 1],
            pose[1] + s * points[:, 0] + c * points[:, 1],
        ]
    )


def scan_points(ranges, angle_min: float, angle_increment: float) -> np.ndarray:
    """(N, 2) beam ends of a LaserScan's ranges in the laser frame (inf ranges stay inf)."""
    ranges = np.asarray(ranges, float)
    angles = angle_min + angle_increment * np.arange(len(ranges))
    return np.column_stack([ranges * np.cos(angles), ranges * np.sin(angles)])


SAME_HEADING = 0.01  # rad: two poses this near in yaw face the same way


def near_pose(a: tuple, b: tuple, reach: float) -> bool:
    """Whether the poses (x, y, yaw) stand at most ``reach`` apart, facing the same way."""
    return (
        math.hypot(a[0] - b[0], a[1] - b[1]) <= reach
        and abs(math.remainder(a[2] - b[2], math.tau)) <= SAME_HEADING
    )
