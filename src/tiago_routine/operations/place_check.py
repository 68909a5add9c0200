"""Whether a placed object stands upright on the delivery table, from a depth frame taken with
the arm home again: an object that toppled or rolled off after its release is a failed place,
not a delivery, and Node A reports it so. Pure: points in, a reason or None out."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiago_routine.models.object_catalog import ObjectSpec


@dataclass(frozen=True)
class PlaceCheckSettings:
    radius: float  # m round the place point that a standing object's points fall within
    min_points: int  # a body is at least this many points
    height_tolerance: float  # m: its highest point this near its height above the top

    @classmethod
    def from_config(cls, config: dict) -> PlaceCheckSettings:
        return cls(
            radius=float(config["radius"]),
            min_points=int(config["min_points"]),
            height_tolerance=float(config["height_tolerance"]),
        )


def place_failure(
    points: np.ndarray,
    centre: tuple[float, float],
    top: float,
    spec: ObjectSpec,
    settings: PlaceCheckSettings,
) -> str | None:
    """Why ``spec`` does not stand upright on the top at height ``top`` round ``centre``
    (x, y; the frame of ``points``, (N, 3)), or None when it does: its points there reach its
    height above the top, no more, no less."""
    points = np.asarray(points, float).reshape(-1, 3)
    near = np.hypot(points[:, 0] - centre[0], points[:, 1] - centre[1]) <= settings.radius
    rise = points[near, 2] - top
    body = rise[(rise > settings.height_tolerance) & (rise < spec.height + 0.1)]
    if len(body) < settings.min_points:
        return (
            f"no body stands within {settings.radius:.2f} m of the place point "
            f"({len(body)} depth points): it fell or rolled off"
        )
    highest = float(body.max())
    if abs(highest - spec.height) > settings.height_tolerance:
        return (
            f"its top is {highest * 100:.1f} cm above the table, not "
            f"{spec.height * 100:.1f} cm: it is not upright"
        )
    return None
