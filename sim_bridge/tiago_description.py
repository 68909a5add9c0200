"""TIAGo's kinematic table (steel, wrist-2017, PAL gripper): links, joints with origins, axes,
limits and servo gains, each link's primitive shapes and mass (facts/robot.md §1, §4, §8).

URDF convention: each child frame at ``xyz`` and fixed-axis ``rpy`` from its parent, joints
about their own z unless an axis is given. The one source of both robot descriptions: the MJCF
(sim_bridge.tiago) and the URDF (sim_bridge.tiago_urdf) are built from it.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

GEOM = mujoco.mjtGeom


def _deg(*angles: float) -> tuple[float, ...]:
    return tuple(np.radians(angles))


@dataclass(frozen=True)
class Joint:
    """A URDF joint: the child frame's origin in the parent and, if it moves, how."""

    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)  # radians
    kind: str = "fixed"  # fixed | revolute | prismatic
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    limits: tuple[float, float] | None = None
    velocity: float | None = None  # rad/s or m/s
    effort: float | None = None  # N m or N
    kp: float | None = None
    kv: float | None = None
    armature: float = 0.0


# Servo gains (robot.md §8: arm 1-4 kp 3000, wrist kp 500, torso 30000, head 20, fingers 1000/80);
# kv and armature (reflected motor inertia) chosen for a critically damped response.
_ARM = {"kp": 3000.0, "kv": 120.0, "armature": 0.25}
_WRIST = {"kp": 500.0, "kv": 12.0, "armature": 0.05}

JOINTS: tuple[Joint, ...] = (
    Joint("base_footprint_joint", "base_footprint", "base_link", (0, 0, 0.0985)),
    Joint("base_laser_joint", "base_link", "base_laser_link", (0.202, 0, -0.004)),
    Joint("wheel_right_joint", "base_link", "wheel_right_link", (0, -0.2022, 0), _deg(-90, 0, 0)),
    Joint("wheel_left_joint", "base_link", "wheel_left_link", (0, 0.2022, 0), _deg(-90, 0, 0)),
    Joint("torso_fixed_joint", "base_link", "torso_fixed_link", (-0.062, 0, 0.193)),
    Joint(
        "torso_lift_joint",
        "torso_fixed_link",
        "torso_lift_link",
        (0, 0, 0.597),
        kind="prismatic",
        limits=(0.0, 0.35),
        velocity=0.07,
        effort=2000.0,
        kp=30000.0,
        kv=3000.0,
        armature=5.0,
    ),
    Joint(
        "head_1_joint",
        "torso_lift_link",
        "head_1_link",
        (0.182, 0, 0),
        kind="revolute",
        limits=(-1.309, 1.309),
        velocity=3.0,
        effort=5.2,
        kp=20.0,
        kv=1.2,
        armature=0.01,
    ),
    Joint(
        "head_2_joint",
        "head_1_link",
        "head_2_link",
        (0.005, 0, 0.098),
        _deg(90, 0, 0),
        kind="revolute",
        limits=(-1.0472, 0.7854),
        velocity=3.0,
        effort=2.8,
        kp=20.0,
        kv=1.2,
        armature=0.01,
    ),
    Joint("xtion_joint", "head_2_link", "xtion_link", (0.0908, 0.08, 0.0), _deg(-90, 0, 0)),
    Joint("xtion_rgb_joint", "xtion_link", "xtion_rgb_frame", (0, 0.022, 0)),
    Joint(
        "xtion_rgb_optical_joint",
        "xtion_rgb_frame",
        "xtion_rgb_optical_frame",
        (0, 0, 0),
        _deg(-90, 0, -90),
    ),
    Joint("xtion_depth_joint", "xtion_link", "xtion_depth_frame", (0, 0.049, 0)),
    Joint(
        "xtion_depth_optical_joint",
        "xtion_depth_frame",
        "xtion_depth_optical_frame",
        (0, 0, 0),
        _deg(-90, 0, -90),
    ),
    Joint(
        "arm_1_joint",
        "torso_lift_link",
        "arm_1_link",
        (0.15505, 0.014, -0.151),
        _deg(0, 0, -90),
        "revolute",
        limits=(0.0, 2.74889),
        velocity=1.95,
        effort=43.0,
        **_ARM,
    ),
    Joint(
        "arm_2_joint",
        "arm_1_link",
        "arm_2_link",
        (0.125, 0.0195, -0.031),
        _deg(90, 0, 0),
        "revolute",
        limits=(-1.5708, 1.09083),
        velocity=1.95,
        effort=43.0,
        **_ARM,
    ),
    Joint(
        "arm_3_joint",
        "arm_2_link",
        "arm_3_link",
        (0.0895, 0, -0.0015),
        _deg(-90, 0, 90),
        "revolute",
        limits=(-3.53429, 1.5708),
        velocity=2.35,
        effort=26.0,
        **_ARM,
    ),
    Joint(
        "arm_4_joint",
        "arm_3_link",
        "arm_4_link",
        (-0.02, -0.027, -0.222),
        _deg(-90, -90, 0),
        "revolute",
        limits=(-0.39270, 2.35619),
        velocity=2.35,
        effort=26.0,
        **_ARM,
    ),
    Joint(
        "arm_5_joint",
        "arm_4_link",
        "arm_5_link",
        (-0.162, 0.02, 0.027),
        _deg(90, -90, -90),
        "revolute",
        limits=(-2.0944, 2.0944),
        velocity=1.95,
        effort=3.0,
        **_WRIST,
    ),
    Joint(
        "arm_6_joint",
        "arm_5_link",
        "arm_6_link",
        (0, 0, 0.15),
        _deg(0, -90, -90),
        "revolute",
        limits=(-1.41372, 1.41372),
        velocity=1.76,
        effort=6.6,
        **_WRIST,
    ),
    Joint(
        "arm_7_joint",
        "arm_6_link",
        "arm_7_link",
        (0, 0, 0),
        _deg(90, 0, 90),
        "revolute",
        limits=(-2.0944, 2.0944),
        velocity=1.76,
        effort=6.6,
        **_WRIST,
    ),
    Joint("arm_tool_joint", "arm_7_link", "arm_tool_link", (0, 0, 0.0573), _deg(90, -90, 180)),
    Joint("gripper_joint", "arm_tool_link", "gripper_link", (0.01, 0, 0), _deg(90, 90, -90)),
    Joint(
        "gripper_right_finger_joint",
        "gripper_link",
        "gripper_right_finger_link",
        (0, 0, 0),
        kind="prismatic",
        axis=(1, 0, 0),
        limits=(0.0, 0.045),
        velocity=0.05,
        effort=32.0,
        kp=1000.0,
        kv=80.0,
        armature=0.02,
    ),
    Joint(
        "gripper_left_finger_joint",
        "gripper_link",
        "gripper_left_finger_link",
        (0, 0, 0),
        kind="prismatic",
        axis=(-1, 0, 0),
        limits=(0.0, 0.045),
        velocity=0.05,
        effort=32.0,
        kp=1000.0,
        kv=80.0,
        armature=0.02,
    ),
    Joint(
        "gripper_grasping_frame_joint",
        "gripper_link",
        "gripper_grasping_frame",
        (0, 0, -0.12),
        _deg(-90, 90, 0),
    ),
)


@dataclass(frozen=True)
class Shape:
    """A primitive geom of a link: MuJoCo type, size, pose in the link frame."""

    type: int
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    fromto: tuple[float, ...] | None = None
    collides: bool = True
    rgba: tuple[float, float, float, float] = (0.75, 0.75, 0.78, 1.0)


WHITE = (0.85, 0.85, 0.87, 1.0)
DARK = (0.15, 0.15, 0.17, 1.0)
GREY = (0.55, 0.56, 0.6, 1.0)


def _capsule(start, end, radius, rgba=WHITE) -> Shape:
    return Shape(GEOM.mjGEOM_CAPSULE, (radius,), fromto=(*start, *end), rgba=rgba)


# Collision and visual geometry from robot.md §4 (primitives), in each link's own frame.
LINK_SHAPES: dict[str, tuple[Shape, ...]] = {
    "base_link": (Shape(GEOM.mjGEOM_CYLINDER, (0.27, 0.14), (0, 0, 0.0615), rgba=WHITE),),
    "wheel_right_link": (Shape(GEOM.mjGEOM_CYLINDER, (0.0985, 0.02), collides=False, rgba=DARK),),
    "wheel_left_link": (Shape(GEOM.mjGEOM_CYLINDER, (0.0985, 0.02), collides=False, rgba=DARK),),
    "torso_fixed_link": (Shape(GEOM.mjGEOM_BOX, (0.09, 0.10, 0.275), (0, 0, 0.277), rgba=GREY),),
    # The upper-body shell, kept behind the shoulder so the arm's first links clear it.
    "torso_lift_link": (
        Shape(GEOM.mjGEOM_BOX, (0.13, 0.165, 0.235), (-0.03, 0, -0.232), rgba=WHITE),
    ),
    "head_1_link": (Shape(GEOM.mjGEOM_CYLINDER, (0.04, 0.03), (0, 0, 0.05), rgba=GREY),),
    # Head box (head_2_link: x forward, y up, z right); its front face stays behind the camera.
    "head_2_link": (Shape(GEOM.mjGEOM_BOX, (0.095, 0.085, 0.13), (-0.01, 0.06, 0), rgba=WHITE),),
    "xtion_link": (
        Shape(GEOM.mjGEOM_BOX, (0.02, 0.09, 0.02), (0.0, 0.035, 0.0), collides=False, rgba=DARK),
    ),
    "arm_1_link": (_capsule((0, 0, 0), (0.125, 0, 0), 0.05),),
    "arm_2_link": (_capsule((0, 0, 0), (0.09, 0, 0), 0.05, GREY),),
    "arm_3_link": (_capsule((0, 0, -0.03), (0, 0, -0.20), 0.05),),
    "arm_4_link": (_capsule((-0.02, 0, 0), (-0.14, 0, 0), 0.05, GREY),),
    "arm_5_link": (Shape(GEOM.mjGEOM_CYLINDER, (0.055, 0.0525), (0, 0, 0.0625), rgba=WHITE),),
    "arm_6_link": (Shape(GEOM.mjGEOM_CYLINDER, (0.04, 0.03), rgba=GREY),),
    "arm_7_link": (Shape(GEOM.mjGEOM_CYLINDER, (0.04, 0.025), (0, 0, 0.03), rgba=DARK),),
    "gripper_link": (Shape(GEOM.mjGEOM_BOX, (0.0515, 0.039, 0.058), (0, 0, -0.04), rgba=GREY),),
    "gripper_right_finger_link": (
        Shape(GEOM.mjGEOM_BOX, (0.005, 0.025, 0.055), (0.005, 0, -0.165), rgba=DARK),
    ),
    "gripper_left_finger_link": (
        Shape(GEOM.mjGEOM_BOX, (0.005, 0.025, 0.055), (-0.005, 0, -0.165), rgba=DARK),
    ),
}


# Masses (robot.md §4), kg; the base lumps wheels, casters and the fixed torso column.
LINK_MASSES = {
    "base_link": 47.0, "torso_fixed_link": 2.0, "torso_lift_link": 6.9, "head_1_link": 0.62,
    "head_2_link": 0.66, "arm_1_link": 1.56, "arm_2_link": 1.80, "arm_3_link": 1.80,
    "arm_4_link": 1.43, "arm_5_link": 0.94, "arm_6_link": 0.30, "arm_7_link": 0.10,
    "gripper_link": 0.60, "gripper_right_finger_link": 0.11, "gripper_left_finger_link": 0.11,
}  # fmt: skip
