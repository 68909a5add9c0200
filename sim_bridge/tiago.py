"""The TIAGo robot (steel, wrist-2017, PAL gripper) built into a MuJoCo ``MjSpec``.

The kinematic table is sim_bridge.tiago_description (the URDF is built from it too). Every
URDF link and frame becomes a MuJoCo body of the same name, so the model's body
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
from transforms3d.euler import euler2quat

from sim_bridge.constants import (
    COLLISION_GROUP,
    CONTACT_ROBOT,
    CONTACT_ROBOT_AFFINITY,
    VISUAL_GROUP_ROBOT,
)
from sim_bridge.tiago_description import (
    DARK,
    GEOM,
    JOINTS,
    LINK_MASSES,
    LINK_SHAPES,
    Shape,
)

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
    return [float(v) for v in euler2quat(roll, pitch, yaw, "sxyz")]


# Base velocity servos on (x, y, yaw): gain N/(m/s) or N m/(rad/s), and force limits.
BASE_SERVO_KV = (3000.0, 3000.0, 300.0)
BASE_SERVO_FORCE = (600.0, 600.0, 150.0)
# Casters: visual spheres under the base.
CASTERS = tuple((x, y, -0.0335 - 0.04) for x in (0.1695, -0.1735) for y in (0.102, -0.102))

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
