"""What a survey of the pick-up table sees that no tag explains: the depth camera's bodies on
the top with no tag seen on them (a tag facing away, or hidden). Node A surveys the side
nearest such a body next: pickable objects stand within reach of their nearest edge, the way
to it kept clear, and the triangle's sloped tag faces that edge. Pure: map-frame points in,
body positions out."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiago_routine.operations.manipulation_scene import label_bodies


@dataclass(frozen=True)
class SurveySettings:
    band: tuple[float, float]  # m above the top: points of bodies standing on it
    body_cell: float  # m: the grid that joins a body's points
    min_points: int  # a body has at least these
    explained_radius: float  # m: a body with a point this near a tag seen is that tag's
    stride: int  # every stride-th depth pixel
    max_range: float  # m

    @classmethod
    def from_config(cls, survey: dict) -> SurveySettings:
        return cls(
            band=(float(survey["band"][0]), float(survey["band"][1])),
            body_cell=float(survey["body_cell"]),
            min_points=int(survey["min_points"]),
            explained_radius=float(survey["explained_radius"]),
            stride=int(survey["stride"]),
            max_range=float(survey["max_range"]),
        )


def unexplained_bodies(
    points: np.ndarray,
    centre: tuple[float, float],
    half: float,
    top: float,
    tags: list[tuple[float, float]],
    settings: SurveySettings,
) -> list[tuple[float, float, float]]:
    """The bodies standing on the square top (``centre``, ``half``, square to the frame, its
    surface at height ``top``) among ``points`` (N, 3), as (x, y) centres and the height of
    their highest point above the top (which tells an object from another), but for those
    with a point within ``explained_radius`` of one of ``tags`` (x, y)."""
    points = np.asarray(points, float).reshape(-1, 3)
    low, high = settings.band
    keep = (points[:, 2] > top + low) & (points[:, 2] < top + high)
    keep &= np.all(np.abs(points[:, :2] - np.asarray(centre, float)) <= half, axis=1)
    xy, heights = points[keep, :2], points[keep, 2] - top
    if not len(xy):
        return []
    body = label_bodies(xy, settings.body_cell)
    explained = np.zeros(len(xy), bool)
    for tx, ty in tags:
        explained |= np.hypot(xy[:, 0] - tx, xy[:, 1] - ty) <= settings.explained_radius
    found = []
    for label in np.unique(body):
        members = body == label
        if np.any(explained & members) or members.sum() < settings.min_points:
            continue
        x, y = xy[members].mean(axis=0)
        found.append((float(x), float(y), float(heights[members].max())))
    return found
