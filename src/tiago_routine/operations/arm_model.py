"""ArmModel: forward kinematics, Jacobians and collision checks of a planning group on a
compiled planning scene (models.planning_scene), plus the group's limits from the robot
description (ranges, and velocities from the joints' user data). No ROS."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import mujoco
import numpy as np

from tiago_routine.models.planning_scene import ATTACHED_PREFIX, SCENE_PREFIX

VELOCITY_USER_INDEX = 0  # jnt_user column of the velocity limit (the description's convention)
# Penetrations up to this depth (m) do not count (numerical contact noise). Grazes must not be
# planned through: in the simulator a wrist of 3 N m stalls against the torso shell.
TOUCH_TOLERANCE = 1e-4


@dataclass(frozen=True)
class Collision:
    first: str
    second: str
    depth: float  # m of penetration (negative: apart, but nearer than the scene's clearance)

    def __str__(self) -> str:
        if self.depth < 0:
            return f"{self.first} is {-self.depth * 1000:.1f} mm from {self.second}"
        return f"{self.first} touches {self.second} ({self.depth * 1000:.0f} mm)"


def _body_or_object(model: mujoco.MjModel, geom: int) -> str:
    name = model.geom(geom).name
    if name.startswith((SCENE_PREFIX, ATTACHED_PREFIX)):
        return name.split("/", 1)[1]
    return model.body(model.geom_bodyid[geom]).name


class ArmModel:
    """One group's kinematics on one compiled planning model; other joints hold ``fixed``."""

    def __init__(
        self,
        model: mujoco.MjModel,
        joints: list[str] | tuple[str, ...],
        tool_frame: str,
        fixed: dict[str, float] | None = None,
    ) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.joints = tuple(joints)
        self.qpos_index = np.array([model.joint(j).qposadr[0] for j in self.joints])
        self.dof_index = np.array([model.joint(j).dofadr[0] for j in self.joints])
        ranges = np.array([model.joint(j).range for j in self.joints])
        self.lower, self.upper = ranges[:, 0].copy(), ranges[:, 1].copy()
        self.velocity = np.array(
            [model.jnt_user[model.joint(j).id][VELOCITY_USER_INDEX] for j in self.joints]
        )
        self.prismatic = np.array(
            [model.jnt_type[model.joint(j).id] == mujoco.mjtJoint.mjJNT_SLIDE for j in self.joints]
        )
        self.tool = model.body(tool_frame).id
        self.own_geoms = [  # the robot's, visual ones too: the depth camera sees those
            g
            for g in range(model.ngeom)
            if model.geom_bodyid[g] != 0 and not model.geom(g).name.startswith(SCENE_PREFIX)
        ]
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._reach: tuple[np.ndarray, float] | None = None  # see beyond_reach
        self.set_fixed(fixed or {})

    def velocity_limit(self, joint: str) -> float:
        """Any joint's velocity limit in the description (a finger's, say)."""
        return float(self.model.jnt_user[self.model.joint(joint).id][VELOCITY_USER_INDEX])

    def set_fixed(self, values: dict[str, float]) -> None:
        """Joints outside the group (fingers, head) at these positions."""
        for name, value in values.items():
            self.data.qpos[self.model.joint(name).qposadr[0]] = value

    def _set(self, q: np.ndarray) -> None:
        self.data.qpos[self.qpos_index] = q
        mujoco.mj_kinematics(self.model, self.data)

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tool frame in base_footprint: position and rotation matrix."""
        self._set(q)
        return self.data.xpos[self.tool].copy(), self.data.xmat[self.tool].reshape(3, 3).copy()

    def frame(self, q: np.ndarray, body: str) -> tuple[np.ndarray, np.ndarray]:
        """Any body's frame in base_footprint at ``q``."""
        self._set(q)
        index = self.model.body(body).id
        return self.data.xpos[index].copy(), self.data.xmat[index].reshape(3, 3).copy()

    def own_points(self, q: np.ndarray, points: np.ndarray, padding: float) -> np.ndarray:
        """Which of ``points`` ((N, 3), base_footprint) lie on the robot itself at ``q``:
        within ``padding`` of a geom's bounding box. A depth camera sees the arm when it is out
        over the table; a self filter (as MoveIt's octomap has) keeps it out of the scene."""
        self._set(q)
        points = np.asarray(points, float).reshape(-1, 3)
        own = np.zeros(len(points), bool)
        if not len(points):
            return own
        low, high = points.min(axis=0) - padding, points.max(axis=0) + padding
        for geom in self.own_geoms:
            rotation = self.data.geom_xmat[geom].reshape(3, 3)
            centre, half = self.model.geom_aabb[geom, :3], self.model.geom_aabb[geom, 3:]
            middle = self.data.geom_xpos[geom] + rotation @ centre
            reach = np.abs(rotation) @ half  # the geom's box, square to the base frame
            if np.any(middle + reach < low) or np.any(middle - reach > high):
                continue  # nowhere near the points (the base and torso, an arm at home)
            # (p - x) R is R^T (p - x) row by row: the points in the geom's frame
            local = (points - self.data.geom_xpos[geom]) @ rotation
            own |= np.all(np.abs(local - centre) <= half + padding, axis=1)
        return own

    def beyond_reach(self, position: np.ndarray) -> float:
        """How far (m) ``position`` lies outside a ball the tool cannot leave: round the first
        rotary joint's anchor with the prismatic joints mid-travel, of radius the rotary
        chain's length (anchor to anchor to the tool frame, fixed on the links) plus their
        half-travel. Negative inside; an IK that must fail can say so at once."""
        if self._reach is None:
            q = (self.lower + self.upper) / 2
            self._set(q)
            rotary = [
                self.model.joint(j).id
                for j, prismatic in zip(self.joints, self.prismatic, strict=True)
                if not prismatic
            ]
            points = [*self.data.xanchor[rotary], self.data.xpos[self.tool]]
            length = sum(float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(points))
            travel = float(np.sum((self.upper - self.lower)[self.prismatic])) / 2
            self._reach = (points[0].copy(), length + travel)
        centre, radius = self._reach
        return float(np.linalg.norm(np.asarray(position, float) - centre)) - radius

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """(6, n): the tool's linear then angular velocity per joint velocity."""
        self._set(q)
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_jacBody(self.model, self.data, self._jacp, self._jacr, self.tool)
        return np.vstack([self._jacp[:, self.dof_index], self._jacr[:, self.dof_index]])

    def collisions(self, q: np.ndarray, allowed: frozenset[str] = frozenset()) -> list[Collision]:
        """Every penetrating contact at ``q``, and every one nearer than its geoms' margin (the
        planning scene's clearance), except those involving a name in ``allowed``."""
        self._set(q)
        mujoco.mj_collision(self.model, self.data)
        count = self.data.ncon
        if count == 0:
            return []
        contacts = self.data.contact
        depth = -contacts.dist[:count]
        found = []
        for index in np.flatnonzero(depth > TOUCH_TOLERANCE - contacts.includemargin[:count]):
            first = _body_or_object(self.model, contacts.geom1[index])
            second = _body_or_object(self.model, contacts.geom2[index])
            if first in allowed or second in allowed:
                continue
            found.append(Collision(first, second, float(depth[index])))
        return found

    def valid(self, q: np.ndarray, allowed: frozenset[str] = frozenset()) -> bool:
        return bool(np.all(q >= self.lower) and np.all(q <= self.upper)) and not self.collisions(
            q, allowed
        )
