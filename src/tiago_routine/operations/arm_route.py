"""The arm's route record, pure: what the gripper holds (``Held``), the motions since the arm
left home (``Motion``), and the way back along them (``way_back``). Node C keeps both on the
parameter server, so a respawned Node C finds what it held and backs out the way it came."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiago_routine.models.object_catalog import ObjectCatalog, ObjectSpec
from tiago_routine.operations.grasps import Pose


@dataclass
class Held:
    """The object in the gripper and how it sits there."""

    spec: ObjectSpec
    object_in_tool: Pose
    grasp: str
    finger: float  # each finger's position while it holds the object (m)

    def as_dict(self) -> dict:
        """Plain numbers (a ROS parameter): what a restarted Node C needs to go on."""
        return {
            "id": self.spec.id,
            "grasp": self.grasp,
            "finger": self.finger,
            "position": self.object_in_tool.position.tolist(),
            "rotation": self.object_in_tool.rotation.ravel().tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict, catalog: ObjectCatalog) -> Held:
        pose = Pose(np.array(data["position"], float), np.reshape(data["rotation"], (3, 3)))
        return cls(catalog[int(data["id"])], pose, str(data["grasp"]), float(data["finger"]))


@dataclass
class Motion:
    """One planned step of a sequence: a feedback status and its trajectory."""

    status: str
    waypoints: np.ndarray
    dense: bool = False  # a Cartesian line (timed through its points)
    transit: bool = False  # planned between poses clear of everything: the transit limits

    def as_dict(self) -> dict:
        """Plain numbers (a ROS parameter)."""
        return {
            "status": self.status,
            "waypoints": self.waypoints.tolist(),
            "dense": self.dense,
            "transit": self.transit,
        }

    @classmethod
    def from_dict(cls, data: dict) -> Motion:
        waypoints = np.array(data["waypoints"], float)
        if waypoints.ndim != 2 or len(waypoints) < 1 or not np.all(np.isfinite(waypoints)):
            raise ValueError(f"waypoints of shape {waypoints.shape}, not finite (N, J)")
        return cls(
            str(data["status"]), waypoints, bool(data["dense"]), bool(data.get("transit", False))
        )

    def reversed(self) -> Motion:
        return Motion(self.status, self.waypoints[::-1], self.dense, self.transit)


def distance_to_path(waypoints: np.ndarray, q: np.ndarray) -> float:
    """The largest-joint distance (rad or m) from ``q`` to the nearest point of the joint-space
    polyline through ``waypoints`` (how a motion's trajectory runs between them)."""
    if len(waypoints) == 1:
        return float(np.abs(q - waypoints[0]).max())
    start, step = waypoints[:-1], np.diff(waypoints, axis=0)
    length = np.maximum(np.einsum("ij,ij->i", step, step), 1e-12)
    along = np.clip(np.einsum("ij,ij->i", q - start, step) / length, 0.0, 1.0)
    return float(np.abs(start + along[:, None] * step - q).max(axis=1).min())


def way_back(route: list[Motion], current: np.ndarray, tolerance: float) -> list[Motion] | None:
    """The motions that take the arm from ``current`` back along ``route`` (the motions it
    ran, in order) to where the route started: from the route's last motion that passes within
    ``tolerance`` of ``current``, reversed, then every motion before it, reversed. None when
    ``current`` is on none of them (the record is stale)."""
    for index in reversed(range(len(route))):
        motion = route[index]
        if distance_to_path(motion.waypoints, current) > tolerance:
            continue
        reached = int(np.argmin(np.linalg.norm(motion.waypoints - current, axis=1)))
        partial = np.array([current, *motion.waypoints[: reached + 1][::-1]])
        steps = [Motion(motion.status, partial, motion.dense)]
        steps += [m.reversed() for m in route[:index][::-1]]
        return [
            Motion(f"backing out: {m.status}", m.waypoints[_moving(m.waypoints)], m.dense)
            for m in steps
        ]
    return None


def _moving(waypoints: np.ndarray) -> np.ndarray:
    """The waypoints that differ from the one before (repeats make zero-length segments)."""
    return np.concatenate([[True], np.linalg.norm(np.diff(waypoints, axis=0), axis=1) > 1e-6])
