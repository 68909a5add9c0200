"""From tag poses to object poses: the geometry behind ObjectsDetector (no ROS).

A tag sits on a known face of a known shape (the object catalogue), so an object's centre and
orientation follow from its tag's pose: T_base_object = T_base_tag * inverse(T_object_tag).
Several frames are fused per tag (median position, mean rotation) to remove jitter.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from transforms3d.quaternions import quat2mat

from tiago_routine.models.object_catalog import ObjectCatalog
from tiago_routine.util.conversions import mean_rotation, quaternion_of, yaw_rotation


@dataclass(frozen=True)
class TagObservation:
    """One tag seen in one frame, already in the robot's frame (base_footprint)."""

    tag_id: int
    position: np.ndarray
    rotation: np.ndarray  # 3x3, columns = the tag frame's axes


@dataclass(frozen=True)
class ObjectPose:
    """A detected body: its id, centre and orientation in base_footprint, frames fused."""

    tag_id: int
    position: np.ndarray
    rotation: np.ndarray
    frames: int

    @property
    def quaternion_xyzw(self) -> np.ndarray:
        return np.array(quaternion_of(self.rotation))


def fuse(observations: Iterable[TagObservation]) -> dict[int, TagObservation]:
    """Per tag id: the median position and the mean rotation of its observations."""
    by_id: dict[int, list[TagObservation]] = {}
    for observation in observations:
        by_id.setdefault(observation.tag_id, []).append(observation)
    fused = {}
    for tag_id, seen in by_id.items():
        position = np.median([o.position for o in seen], axis=0)
        rotation = mean_rotation([o.rotation for o in seen])
        fused[tag_id] = TagObservation(tag_id, position, rotation)
    return fused


def upright(rotation: np.ndarray) -> np.ndarray:
    """The rotation about the vertical closest to ``rotation``'s heading (its x axis)."""
    heading = rotation[:, 0]
    return yaw_rotation(float(np.arctan2(heading[1], heading[0])))


def object_from_tag(
    tag: TagObservation, catalog: ObjectCatalog, frames: int = 1, assume_upright: bool = True
) -> ObjectPose:
    """The object's pose from its tag's pose, through the tag's placement on the object.

    Bodies standing on a table are upright: with ``assume_upright`` only the tag's heading is
    trusted. A small tag's tilt is the least certain part of its pose (a 2.6 cm tag at 0.8 m
    can come out tens of degrees off), and the tilt would move the centre by up to the tag's
    height above it.
    """
    offset, quaternion = catalog.tag_pose(tag.tag_id)
    tag_in_object = quat2mat(quaternion)  # the catalogue's (w, x, y, z)
    rotation = tag.rotation @ tag_in_object.T
    if assume_upright:
        rotation = upright(rotation)
    position = tag.position - rotation @ np.asarray(offset)
    return ObjectPose(tag.tag_id, position, rotation, frames)


def detect_objects(
    frames: list[list[TagObservation]], catalog: ObjectCatalog, assume_upright: bool = True
) -> tuple[list[ObjectPose], list[ObjectPose]]:
    """Fuse observations over frames; split into pickable objects and obstacles, by id."""
    counts: dict[int, int] = {}
    for frame in frames:
        for tag_id in {o.tag_id for o in frame}:
            counts[tag_id] = counts.get(tag_id, 0) + 1
    fused = fuse(o for frame in frames for o in frame if o.tag_id in catalog)
    poses = [
        object_from_tag(tag, catalog, counts[tag_id], assume_upright)
        for tag_id, tag in sorted(fused.items())
    ]
    objects = [p for p in poses if catalog[p.tag_id].is_pickable]
    obstacles = [p for p in poses if not catalog[p.tag_id].is_pickable]
    return objects, obstacles
