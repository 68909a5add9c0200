"""The TIAGo robot (steel, wrist-2017, PAL gripper) built into a MuJoCo ``MjSpec``.

The kinematic table below restates ``facts/robot.md`` §1 (URDF convention: each child frame at
``xyz`` and fixed-axis ``rpy`` from its parent, joints about their own z unless an axis is
given). Every URDF link and frame becomes a MuJoCo body of the same name, so the model's body
tree *is* the tf tree; the compiled model (on the parameter server as
``/robot_description_mjcf``) is the one source of joint names, limits and geometry.

The base is a planar body (x, y, yaw slides/hinge from the world) driven by velocity servos:
the bridge turns (v, omega) into their targets, so the base moves as a differential drive and
still stops physically at a wall. Torso, arm, head and fingers are position servos with the
gains and effort limits of the real controllers. Wheels and casters are visual only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from sim_bridge.constants import (
    COLLISION_GROUP,
    CONTACT_ROBOT,
    CONTACT_ROBOT_AFFINITY,
    VISUAL_GROUP_ROBOT,
)

GEOM = mujoco.mjtGeom
HINGE, SLIDE = mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE

# Camera intrinsics of the simulated Xtion (robot.md §5): 640x480, fx = fy = 522.19.
CAMERA_WIDTH, CAMERA_HEIGHT = 640, 480
CAMERA_FX = 522.19
CAMERA_FOVY_DEG = float(np.degrees(2.0 * np.arctan(CAMERA_HEIGHT / 2.0 / CAMERA_FX)))
CAMERA_NAME = "xtion_rgb"
LASER_SITE = "base_laser"

# The planar base joints (world -> base_footprint): not TIAGo joints, the simulator's stand-in
# for the floor contact of the wheels.
BASE_JOINTS = ("base_x_joint", "base_y_joint", "base_yaw_joint")


def quat_from_rpy(roll: float, pitch: float, yaw: float) -> list[float]:
    """MuJoCo (w, x, y, z) quaternion of R = Rz(yaw) Ry(pitch) Rx(roll), angles in radians."""
    x, y, z, w = Rotation.from_euler("xyz", [roll, pitch, yaw]).as_quat()
    return [w, x, y, z]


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
# Base velocity servos on (x, y, yaw): gain N/(m/s) or N m/(rad/s), and force limits.
BASE_SERVO_KV = (3000.0, 3000.0, 300.0)
BASE_SERVO_FORCE = (600.0, 600.0, 150.0)
# Casters: visual spheres under the base.
CASTERS = tuple((x, y, -0.0335 - 0.04) for x in (0.1695, -0.1735) for y in (0.102, -0.102))

# Masses (robot.md §4), kg; the base lumps wheels, casters and the fixed torso column.
LINK_MASSES = {
    "base_link": 47.0, "torso_fixed_link": 2.0, "torso_lift_link": 6.9, "head_1_link": 0.62,
    "head_2_link": 0.66, "arm_1_link": 1.56, "arm_2_link": 1.80, "arm_3_link": 1.80,
    "arm_4_link": 1.43, "arm_5_link": 0.94, "arm_6_link": 0.30, "arm_7_link": 0.10,
    "gripper_link": 0.60, "gripper_right_finger_link": 0.11, "gripper_left_finger_link": 0.11,
}  # fmt: skip
# Joint user data (URDF's <limit velocity=...>): jnt_user[:, VELOCITY_USER_INDEX] holds each moving
# joint's velocity limit, rad/s or m/s, so that planners read it from the robot description.
VELOCITY_USER_INDEX = 0
# Bodies whose weight the real controllers carry (their servos hold a pose, not fight gravity).
GRAVITY_COMPENSATED_ROOT = "torso_lift_link"

# Contact between the finger pads and what they hold: high friction, stiff, with torsional and
# rolling friction so that a held object neither slides nor spins out (condim 6).
FINGER_FRICTION = (1.5, 0.02, 0.002)
FINGER_CONDIM = 6
# Pairs that touch by construction, beyond the parent-child pairs MuJoCo excludes itself: links
# two apart across a short or zero-length link, and the two finger pads (closed, they meet).
EXCLUDED_PAIRS = (
    ("arm_1_link", "arm_3_link"),
    ("arm_5_link", "arm_7_link"),
    ("gripper_right_finger_link", "gripper_left_finger_link"),
)


@dataclass
class RobotHandles:
    """Names of what the builder created, for the world builder and the tests."""

    joints: list[str] = field(default_factory=list)
    actuators: list[str] = field(default_factory=list)
    frames: list[str] = field(default_factory=list)


def _add_shape(body: mujoco.MjsBody, shape: Shape, name: str, mass: float) -> None:
    geom = body.add_geom(name=name, type=shape.type, rgba=list(shape.rgba))
    size = list(shape.size) + [0.0] * (3 - len(shape.size))
    geom.size = size
    if shape.fromto is not None:
        geom.fromto = list(shape.fromto)
    else:
        geom.pos = list(shape.pos)
        geom.quat = quat_from_rpy(*shape.rpy)
    if shape.collides:
        geom.contype, geom.conaffinity = CONTACT_ROBOT, CONTACT_ROBOT_AFFINITY
        geom.group = COLLISION_GROUP
        geom.mass = mass
    else:
        geom.contype = geom.conaffinity = 0
        geom.group = VISUAL_GROUP_ROBOT
        geom.mass = 0.0


def add_tiago(spec: mujoco.MjSpec, parent: mujoco.MjsBody) -> RobotHandles:
    """Add TIAGo under ``parent`` (its pose lives in the base joints); returns what was made."""
    handles = RobotHandles()
    spec.nuser_jnt = max(spec.nuser_jnt, VELOCITY_USER_INDEX + 1)
    footprint = parent.add_body(name="base_footprint", pos=[0, 0, 0])
    handles.frames.append("base_footprint")
    # The planar base: slides along world x and y, turns about world z.
    for name, kind, axis in zip(BASE_JOINTS, (SLIDE, SLIDE, HINGE), np.eye(3), strict=True):
        footprint.add_joint(name=name, type=kind, axis=list(axis))
        handles.joints.append(name)
    footprint.mass = 0.01
    footprint.inertia = [1e-4, 1e-4, 1e-4]
    footprint.explicitinertial = True

    bodies = {"base_footprint": footprint}
    for joint in JOINTS:
        parent_body = bodies[joint.parent]
        body = parent_body.add_body(
            name=joint.child, pos=list(joint.xyz), quat=quat_from_rpy(*joint.rpy)
        )
        bodies[joint.child] = body
        handles.frames.append(joint.child)
        shapes = LINK_SHAPES.get(joint.child, ())
        mass = LINK_MASSES.get(joint.child, 0.0)
        for index, shape in enumerate(shapes):
            _add_shape(body, shape, f"{joint.child}_geom{index}", mass / len(shapes))
        if joint.kind == "fixed":
            continue
        mj_joint = body.add_joint(
            name=joint.name,
            type=HINGE if joint.kind == "revolute" else SLIDE,
            axis=list(joint.axis),
            range=list(joint.limits),
            armature=joint.armature,
            damping=0.0,
        )
        mj_joint.userdata = [joint.velocity]
        mj_joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        mj_joint.actfrcrange = [-joint.effort, joint.effort]
        handles.joints.append(joint.name)
        actuator = spec.add_actuator(
            name=f"{joint.name}_position", target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        actuator.set_to_position(kp=joint.kp, kv=joint.kv)
        actuator.ctrlrange = list(joint.limits)
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = [-joint.effort, joint.effort]
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        handles.actuators.append(actuator.name)

    # Gravity compensation for everything the torso lifts (the real servos hold their pose).
    def compensate(body: mujoco.MjsBody) -> None:
        body.gravcomp = 1.0
        for child in body.bodies:
            compensate(child)

    compensate(bodies[GRAVITY_COMPENSATED_ROOT])

    for index, pos in enumerate(CASTERS):
        bodies["base_link"].add_geom(
            name=f"caster_{index}",
            type=GEOM.mjGEOM_SPHERE,
            size=[0.025, 0, 0],
            pos=list(pos),
            contype=0,
            conaffinity=0,
            group=VISUAL_GROUP_ROBOT,
            rgba=list(DARK),
            mass=0.0,
        )
    for side in ("right", "left"):
        bodies[f"gripper_{side}_finger_link"].first_geom().friction = list(FINGER_FRICTION)
        bodies[f"gripper_{side}_finger_link"].first_geom().condim = FINGER_CONDIM
        bodies[f"gripper_{side}_finger_link"].first_geom().priority = 1

    # Base velocity servos (the bridge sets world-frame targets from cmd_vel).
    for name, kv, force in zip(BASE_JOINTS, BASE_SERVO_KV, BASE_SERVO_FORCE, strict=True):
        actuator = spec.add_actuator(
            name=f"{name}_velocity", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        actuator.set_to_velocity(kv=kv)
        actuator.forcerange = [-force, force]
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        handles.actuators.append(actuator.name)

    bodies["base_laser_link"].add_site(name=LASER_SITE, size=[0.01, 0, 0])
    # MuJoCo cameras look along -z with +y up; the optical frame looks along +z with +y down.
    bodies["xtion_rgb_optical_frame"].add_camera(
        name=CAMERA_NAME, fovy=CAMERA_FOVY_DEG, quat=[0.0, 1.0, 0.0, 0.0]
    )
    for first, second in EXCLUDED_PAIRS:
        spec.add_exclude(bodyname1=first, bodyname2=second)
    return handles


def robot_description_xml() -> str:
    """MJCF of the robot alone (no world, no objects): what goes on ``/robot_description_mjcf``
    for the routine's kinematic model, as URDF goes on ``robot_description``."""
    spec = mujoco.MjSpec()
    spec.modelname = "tiago"
    spec.compiler.degree = False
    add_tiago(spec, spec.worldbody)
    spec.compile()
    return spec.to_xml()
