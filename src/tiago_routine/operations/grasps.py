"""Grasp and place candidates per shape (the original's "above / pick" poses, generalized).

The tool frame is gripper_grasping_frame: x is the approach axis (from the palm toward the
fingertips), y the axis the fingers close along. A top grasp points x down and closes across a
pair of parallel faces: a box's four face pairs, a hexagonal prism's six flats, a triangular
prism's two end faces. The hexagon also gets side grasps (approach level, from the robot),
as the original tried. Each candidate holds its tool pose, a pre-grasp pose back along the
approach, the lifted pose and the object's pose in the tool frame (to place it later). No ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tiago_routine.models.object_catalog import ObjectSpec
from tiago_routine.util.settings import from_section

UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class GraspSettings:
    fingertip_clearance: float = 0.015
    finger_clearance: float = 0.015
    approach_distance: float = 0.10
    lift: float = 0.12
    place_clearance: float = 0.01
    place_height: float = 0.12
    place_yaws: int = 12
    side_grasp_height: float = 0.5

    @classmethod
    def from_config(cls, config: dict) -> GraspSettings:
        return from_section(cls, config)


@dataclass(frozen=True)
class Pose:
    position: np.ndarray
    rotation: np.ndarray  # 3x3

    def compose(self, other: Pose) -> Pose:
        return Pose(self.position + self.rotation @ other.position, self.rotation @ other.rotation)

    def inverse(self) -> Pose:
        return Pose(-self.rotation.T @ self.position, self.rotation.T)

    def moved(self, offset: np.ndarray) -> Pose:
        return Pose(self.position + offset, self.rotation)

    @classmethod
    def from_quaternion(cls, position, quaternion_xyzw) -> Pose:
        return cls(np.asarray(position, float), Rotation.from_quat(quaternion_xyzw).as_matrix())


@dataclass(frozen=True)
class Grasp:
    name: str
    tool: Pose  # at the grasp
    pre_grasp: Pose
    lifted: Pose
    object_in_tool: Pose
    width: float  # across the faces the fingers close on


@dataclass(frozen=True)
class FingerGeometry:
    """Where the finger pads reach along the tool's x axis (from the model): ``tip`` is the
    farthest point of a pad, ``middle`` the pads' centre."""

    tip: float
    middle: float


def _tool_rotation(approach: np.ndarray, closing: np.ndarray) -> np.ndarray:
    x = approach / np.linalg.norm(approach)
    y = closing - (closing @ x) * x
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def closing_directions(spec: ObjectSpec) -> list[tuple[float, float]]:
    """(angle in the object's xy plane, width) of each pair of faces the fingers can close on."""
    if spec.shape == "box":
        size = spec.dimensions["size"]
        return [(k * math.pi / 2, float(size[k % 2])) for k in range(4)]
    if spec.shape == "hexagonal_prism":
        flats = 2.0 * float(spec.dimensions["circumradius"]) * math.cos(math.pi / 6)
        return [(math.pi / 6 + k * math.pi / 3, flats) for k in range(6)]
    if spec.shape == "triangular_prism":
        return [
            (0.0, float(spec.dimensions["length"])),
            (math.pi, float(spec.dimensions["length"])),
        ]
    raise ValueError(f"no grasps for shape {spec.shape!r}")


def grasp_candidates(
    spec: ObjectSpec, object_pose: Pose, fingers: FingerGeometry, settings: GraspSettings
) -> list[Grasp]:
    """Grasps of the object at ``object_pose`` (its centre, base_footprint), best first: top
    grasps whose closing axis is most across the robot's reach (the wrist's natural turn),
    then side grasps (hexagon only)."""
    centre = object_pose.position
    bottom = centre[2] - spec.height / 2
    reach = np.array([centre[0], centre[1], 0.0])
    reach /= np.linalg.norm(reach)
    candidates = []
    for angle, width in closing_directions(spec):
        closing = object_pose.rotation @ np.array([math.cos(angle), math.sin(angle), 0.0])
        rotation = _tool_rotation(-UP, closing)
        height = bottom + settings.fingertip_clearance + fingers.tip
        tool = Pose(np.array([centre[0], centre[1], height]), rotation)
        score = abs(rotation[:, 1] @ np.cross(UP, reach))  # 1: closing across the reach
        candidates.append((-score, f"top {math.degrees(angle):.0f} deg", tool, width))
    if spec.shape == "hexagonal_prism":
        for angle, width in closing_directions(spec):
            closing = object_pose.rotation @ np.array([math.cos(angle), math.sin(angle), 0.0])
            closing[2] = 0.0
            approach = np.cross(closing, UP)
            if approach @ reach < 0:
                approach = -approach
            if approach @ reach < math.cos(math.radians(40)):
                continue  # only side grasps from roughly where the robot stands
            rotation = _tool_rotation(approach, closing)
            point = centre.copy()
            point[2] = bottom + settings.side_grasp_height * spec.height
            tool = Pose(point - fingers.middle * rotation[:, 0], rotation)
            candidates.append(
                (2.0 - approach @ reach, f"side {math.degrees(angle):.0f} deg", tool, width)
            )
    grasps = []
    for _score, name, tool, width in sorted(candidates, key=lambda c: c[0]):
        approach = tool.rotation[:, 0]
        grasps.append(
            Grasp(
                name=name,
                tool=tool,
                pre_grasp=tool.moved(-settings.approach_distance * approach),
                lifted=tool.moved(settings.lift * UP),
                object_in_tool=tool.inverse().compose(object_pose),
                width=width,
            )
        )
    return grasps


def place_candidates(
    spec: ObjectSpec,
    object_in_tool: Pose,
    table_centre: np.ndarray,
    table_top: float,
    settings: GraspSettings,
) -> list[tuple[Pose, Pose]]:
    """(above, release) tool poses that set the held object upright on the table's centre,
    one pair per yaw about the vertical, yaw 0 first."""
    tool_in_object = object_in_tool.inverse()
    pairs = []
    for k in range(settings.place_yaws):
        yaw = (k + 1) // 2 * (1 if k % 2 else -1) * math.tau / settings.place_yaws
        rotation = Rotation.from_euler("z", yaw).as_matrix()
        centre_z = table_top + settings.place_clearance + spec.height / 2
        release = Pose(np.array([table_centre[0], table_centre[1], centre_z]), rotation)
        above = release.moved(settings.place_height * UP)
        pairs.append((above.compose(tool_in_object), release.compose(tool_in_object)))
    return pairs
