"""The planning scene (MoveIt's role): the robot description plus collision objects, compiled
into one MuJoCo model for collision checking, forward kinematics and Jacobians.

Everything is in base_footprint: the description's planar base joints stay at zero, so
MuJoCo's world frame is the robot's base frame. Collision objects are boxes or cylinders; an
object the gripper holds becomes a geom of the link that carries it (MoveIt's attached
object), so it moves with the arm and is checked against the scene and the other links.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

SHAPES = {"box": mujoco.mjtGeom.mjGEOM_BOX, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER}
# Collision filtering in the planning model: robot links collide with each other (the
# description's exclusions and MuJoCo's parent-child rule remain) and with scene objects;
# scene objects never with each other.
ROBOT_TYPE, SCENE_TYPE = 1, 2
SCENE_PREFIX = "scene/"
ATTACHED_PREFIX = "attached/"


@dataclass(frozen=True)
class CollisionObject:
    """A box (``size`` = half extents x, y, z) or a cylinder (``size`` = radius, half height)
    at ``position`` with orientation ``quaternion`` (w, x, y, z)."""

    name: str
    shape: str
    size: tuple[float, ...]
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"{self.name}: unknown shape {self.shape!r}; use {sorted(SHAPES)}")
        expected = 3 if self.shape == "box" else 2
        if len(self.size) != expected or min(self.size) <= 0 or not np.all(np.isfinite(self.size)):
            raise ValueError(f"{self.name}: a {self.shape} needs {expected} positive sizes")

    def padded(self, padding: float) -> CollisionObject:
        """The same object ``padding`` larger on every side."""
        return replace(self, size=tuple(s + padding for s in self.size))

    @property
    def rotation(self) -> np.ndarray:
        """The object's axes in its frame (3x3, from ``quaternion``)."""
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, np.asarray(self.quaternion, float))
        return rotation.reshape(3, 3)

    def contains(self, points: np.ndarray) -> bool | np.ndarray:
        """Whether ``points`` (a point, or (N, 3); same frame as the object) lie inside it."""
        points = np.asarray(points, float)
        local = (points.reshape(-1, 3) - self.position) @ self.rotation
        if self.shape == "box":
            inside = np.all(np.abs(local) <= self.size, axis=1)
        else:
            inside = (np.hypot(local[:, 0], local[:, 1]) <= self.size[0]) & (
                np.abs(local[:, 2]) <= self.size[1]
            )
        return bool(inside[0]) if points.ndim == 1 else inside


@dataclass
class PlanningScene:
    """Collision objects in base_footprint and objects attached to robot links."""

    objects: dict[str, CollisionObject] = field(default_factory=dict)
    attached: dict[str, tuple[CollisionObject, str]] = field(default_factory=dict)

    def add(self, obj: CollisionObject) -> None:
        self.objects[obj.name] = obj

    def remove(self, name: str) -> CollisionObject:
        if name not in self.objects:
            raise KeyError(f"no collision object {name!r}; scene has {sorted(self.objects)}")
        return self.objects.pop(name)

    def attach(self, obj: CollisionObject, link: str) -> None:
        """Carry ``obj`` (its pose given in ``link``'s frame) with ``link``."""
        self.objects.pop(obj.name, None)
        self.attached[obj.name] = (obj, link)

    def detach(self, name: str) -> None:
        self.attached.pop(name, None)

    def compile(self, robot_xml: str, clearance: float = 0.0) -> mujoco.MjModel:
        """The robot description with the scene's geoms, ready for MjData.

        ``clearance`` (m) becomes the scene geoms' contact margin: ArmModel then counts a link
        or held object nearer than that to a scene object as a collision, so a path checked at
        discrete steps keeps its distance between them too."""
        spec = mujoco.MjSpec.from_string(robot_xml)
        for geom in spec.geoms:
            if geom.contype or geom.conaffinity:
                geom.contype, geom.conaffinity = ROBOT_TYPE, ROBOT_TYPE
        for obj in self.objects.values():
            _add_geom(spec.worldbody, obj, SCENE_PREFIX, SCENE_TYPE, ROBOT_TYPE, clearance)
        for obj, link in self.attached.values():
            body = spec.body(link)
            if body is None:
                raise KeyError(f"cannot attach {obj.name!r}: the robot has no link {link!r}")
            _add_geom(body, obj, ATTACHED_PREFIX, ROBOT_TYPE, ROBOT_TYPE | SCENE_TYPE)
        return spec.compile()


def _add_geom(
    body, obj: CollisionObject, prefix: str, contype: int, conaffinity: int, margin: float = 0.0
) -> None:
    size = list(obj.size) + [0.0] * (3 - len(obj.size))
    body.add_geom(
        name=prefix + obj.name,
        type=SHAPES[obj.shape],
        size=size,
        pos=list(obj.position),
        quat=list(obj.quaternion),
        contype=contype,
        conaffinity=conaffinity,
        margin=margin,
        mass=0.0,
        density=0.0,
    )
