"""ObstaclesDetector (the original's): the movable obstacles the laser sees, as circles.

The scan's points (map frame) are split into clusters at gaps, points explained by the map's
walls are dropped, a circle is fitted to each remaining cluster by least squares, and the
circles whose radius is plausible are returned. Several scans' circles are merged by
averaging those that coincide."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiago_routine.util.circle import Circle, fit_circle

MERGE_DISTANCE = 0.15  # m: circles of different scans this close are the same obstacle


@dataclass
class ObstaclesSettings:
    cluster_gap: float = 0.1
    min_points: int = 5
    wall_distance: float = 0.12
    radius_range: tuple[float, float] = (0.1, 0.35)
    scans: int = 5
    max_range: float = 6.0
    # s the base has stood still when a navigation goal succeeds (move_base's arrival
    # settle): the scans of that time count when the buffer lacks the last ones before it
    standing: float = 0.0

    @classmethod
    def from_config(cls, config: dict) -> ObstaclesSettings:
        local = dict(config["obstacles_detector"])
        local["radius_range"] = tuple(local["radius_range"])
        local["standing"] = float(config["local_planner"]["arrival_settle"])
        return cls(**{k: v for k, v in local.items() if k in cls.__dataclass_fields__})


def clusters(
    points: np.ndarray, gap: float, keep: np.ndarray | None = None, min_points: int = 1
) -> list[np.ndarray]:
    """Runs of consecutive points (in scan order), each within ``gap`` of the one before,
    among the finite points ``keep`` marks (all by default): a point left out ends a run.
    Only runs of ``min_points`` or more (labelled at once: a scan has hundreds of runs, most
    a point or two, and a Python loop over them costs more than the few circle fits)."""
    points = np.asarray(points, float)
    if len(points) == 0:
        return []
    kept = np.isfinite(points).all(axis=1)
    if keep is not None:
        kept &= keep
    near = np.linalg.norm(np.diff(points, axis=0), axis=1) <= gap
    starts = np.concatenate([[True], ~(near & kept[1:] & kept[:-1])])
    labels = np.cumsum(starts) - 1
    sizes = np.bincount(labels[kept], minlength=labels[-1] + 1)
    return [points[labels == label] for label in np.flatnonzero(sizes >= min_points)]


def circles_in_scan(points: np.ndarray, wall_distance, settings: ObstaclesSettings) -> list[Circle]:
    """Circles in one scan's ordered points (map frame); ``wall_distance(xs, ys)`` is the
    distance to the nearest mapped wall."""
    points = np.asarray(points, float)
    if len(points) == 0:
        return []
    # Wall points split runs too: an obstacle against a wall stays separate from it.
    off_wall = wall_distance(points[:, 0], points[:, 1]) > settings.wall_distance
    found = []
    for cluster in clusters(points, settings.cluster_gap, off_wall, settings.min_points):
        circle = fit_circle(cluster)
        low, high = settings.radius_range
        if low <= circle.radius <= high and circle.rms < 0.03:
            found.append(circle)
    return found


def merge(per_scan: list[list[Circle]], min_share: float = 0.5) -> list[Circle]:
    """Average the circles that recur across scans (within MERGE_DISTANCE); keep those seen
    in at least ``min_share`` of the scans."""
    groups: list[list[Circle]] = []
    for circles in per_scan:
        for circle in circles:
            for group in groups:
                mean = np.mean([[c.x, c.y] for c in group], axis=0)
                if np.hypot(circle.x - mean[0], circle.y - mean[1]) < MERGE_DISTANCE:
                    group.append(circle)
                    break
            else:
                groups.append([circle])
    needed = max(1, int(np.ceil(min_share * len(per_scan))))
    merged = []
    for group in groups:
        if len(group) >= needed:
            merged.append(
                Circle(
                    float(np.mean([c.x for c in group])),
                    float(np.mean([c.y for c in group])),
                    float(np.mean([c.radius for c in group])),
                    float(np.mean([c.rms for c in group])),
                )
            )
    return merged
