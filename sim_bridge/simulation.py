"""Simulation: the robot's controllers and sensors on one MuJoCo world, with no ROS in it.

The bridge node drives it from its physics loop and its ROS callbacks; tests drive it directly.
All access goes through ``lock`` (an RLock): the physics loop holds it while stepping, ROS
callbacks while they read or change the state.
"""

from __future__ import annotations

import itertools
import math
import threading
from dataclasses import dataclass, field

import mujoco
import numpy as np
import yaml

from sim_bridge.base_drive import BaseLimits, DiffDriveCommand, Odometry
from sim_bridge.constants import CONTACT_ROBOT, ROBOT_NAME
from sim_bridge.sensors import LaserScanner
from sim_bridge.tiago import BASE_JOINTS
from sim_bridge.trajectory import (
    ActiveTrajectory,
    ControllerSpec,
    Outcome,
    TrajectoryPoint,
    validate_trajectory,
)
from sim_bridge.world import ATTACH_LINK, ROBOT_CONTACT_SENSOR, World
from tiago_routine.util.paths import config_file

PREEMPTED = Outcome(code=1, message="preempted")  # not a control_msgs code: the caller's word
FINGER_BODIES = ("gripper_left_finger_link", "gripper_right_finger_link")
# The finger pads' sliding friction while a slipping grasp (a fault) holds nothing: without the
# weld their own friction held the object as firmly, and nothing slipped.
SLIP_FRICTION = 0.05


@dataclass
class TrajectoryHandle:
    """One trajectory's progress, shared between the physics loop and an action server."""

    controller: str
    trajectory: ActiveTrajectory
    done: threading.Event = field(default_factory=threading.Event)
    outcome: Outcome | None = None
    desired: np.ndarray | None = None
    actual: np.ndarray | None = None
    velocity: np.ndarray | None = None

    def finish(self, outcome: Outcome) -> None:
        self.outcome = outcome
        self.done.set()


def load_controller_specs(model: mujoco.MjModel) -> tuple[dict[str, ControllerSpec], dict]:
    """Controller specs from config/controllers.yaml, limits from the compiled model."""
    config = yaml.safe_load(config_file("controllers.yaml").read_text())
    specs = {}
    for name, entry in config["controllers"].items():
        joints = tuple(entry["joints"])
        specs[name] = ControllerSpec(
            name=name,
            joints=joints,
            limits={j: tuple(float(v) for v in model.joint(j).range) for j in joints},
            goal_tolerance=float(entry["goal_tolerance"]),
            goal_time=float(entry["goal_time"]),
            stall_velocity=entry.get("stall_velocity"),
            stall_time=float(entry.get("stall_time", 0.1)),
        )
    return specs, config["mobile_base_controller"]


@dataclass
class ContactRecord:
    """When a robot body touched another body (sim s) and in how many physics steps."""

    first: float
    last: float
    steps: int


class Simulation:
    """Physics, controllers, odometry and sensors of one world."""

    def __init__(self, world: World, seed: int | None = None) -> None:
        self.world = world
        self.model = world.model
        self.data = world.make_data()
        self.lock = threading.RLock()
        self.controllers, base_config = load_controller_specs(self.model)
        self.drive = DiffDriveCommand(BaseLimits.from_config(base_config))
        drift = world.scenario.odometry
        self.odometry = Odometry(
            linear_scale_error=float(drift.get("linear_scale_error", 0.0)),
            angular_scale_error=float(drift.get("angular_scale_error", 0.0)),
        )
        self.laser = LaserScanner(self.model)
        self.laser_noise = world.scenario.laser_noise_stddev
        self.rng = np.random.default_rng(seed)
        self._active: dict[str, TrajectoryHandle | None] = dict.fromkeys(self.controllers)
        self._qpos = {j: self.model.joint(j).qposadr[0] for j in self._all_joints()}
        self._dof = {j: self.model.joint(j).dofadr[0] for j in self._all_joints()}
        self._servo = {
            j: self.model.actuator(f"{j}_position").id
            for spec in self.controllers.values()
            for j in spec.joints
        }
        self._base_servo = [self.model.actuator(f"{j}_velocity").id for j in BASE_JOINTS]
        self.joint_names = [j for spec in self.controllers.values() for j in spec.joints]
        self._joint_qpos = np.array([self._qpos[j] for j in self.joint_names])
        self._joint_dof = np.array([self._dof[j] for j in self.joint_names])
        self._finger_geoms = [
            g
            for body in map(self.model.body, FINGER_BODIES)
            for g in range(body.geomadr[0], body.geomadr[0] + body.geomnum[0])
        ]
        self._finger_friction = self.model.geom_friction[self._finger_geoms, 0].copy()
        # Ground truth for tests: every contact between a robot geom and the world or an object.
        self._robot_geom = (self.model.geom_contype & CONTACT_ROBOT) != 0
        # Per geom pair: -1, or the index in _contact_keys of (the robot's body, the other's
        # body or wall) when one geom is the robot's and the other not.
        names = [self._contact_name(g) for g in range(self.model.ngeom)]
        index: dict[tuple[str, str], int] = {}
        self._contact_pair = np.full((self.model.ngeom, self.model.ngeom), -1)
        ours, theirs = np.flatnonzero(self._robot_geom), np.flatnonzero(~self._robot_geom)
        for i, j in itertools.product(ours, theirs):
            code = index.setdefault((names[i], names[j]), len(index))
            self._contact_pair[i, j] = self._contact_pair[j, i] = code
        self._contact_keys = list(index)
        # The physics step's own views of data's arrays: each ``data.qpos`` makes a new one.
        self._qpos_array, self._qvel_array = self.data.qpos, self.data.qvel
        self._ctrl_array = self.data.ctrl
        self._yaw_qpos = int(self._qpos["base_yaw_joint"])
        self._base_dof = [int(self._dof[j]) for j in BASE_JOINTS]
        sensor = self.model.sensor(ROBOT_CONTACT_SENSOR).adr[0]
        self._robot_contacts = self.data.sensordata[sensor : sensor + 1]  # a view, read per step
        self.contacts: dict[tuple[str, str], ContactRecord] = {}
        # Each controller's joints as index arrays into ctrl, qpos and qvel (a physics step
        # reads and writes them all at once).
        tables = (self._servo, self._qpos, self._dof)
        self._controller_index = {
            name: tuple(np.array([table[j] for j in spec.joints]) for table in tables)
            for name, spec in self.controllers.items()
        }

    def _all_joints(self) -> list[str]:
        return [
            self.model.joint(i).name
            for i in range(self.model.njnt)
            if self.model.jnt_type[i] != mujoco.mjtJoint.mjJNT_FREE
        ]

    @property
    def time(self) -> float:
        return float(self.data.time)

    # --- stepping -------------------------------------------------------------------------------
    def step(self, count: int = 1) -> None:
        """Advance physics by ``count`` steps, running the controllers at every step."""
        dt = self.model.opt.timestep
        with self.lock:
            for _ in range(count):
                self._apply_base(dt)
                for handle in self._active.values():
                    if handle is not None:
                        self._apply_trajectory(handle, dt)
                mujoco.mj_step(self.model, self.data)
                if self._robot_contacts[0]:
                    self._log_contacts()
                linear, angular = self.base_velocity()
                self.odometry.integrate(linear, angular, dt)
                for name, handle in self._active.items():
                    if handle is not None:
                        self._judge(name, handle)

    def _log_contacts(self) -> None:
        """This step's touching (robot, other) body pairs into ``contacts``, each pair once
        however many contact points it has: the pairs come from a table lookup over the
        contact list, Python runs per pair only (looped over, a held object's finger contacts
        cost more than the step's physics)."""
        contact = self.data.contact  # this step's contacts (ncon of them)
        geoms = contact.geom
        codes = self._contact_pair[geoms[:, 0], geoms[:, 1]]
        # robot against the rest, touching (not merely within the contact margin)
        codes = codes[(codes >= 0) & (contact.dist <= 0.0)]
        now = self.time
        for code in set(codes.tolist()):
            key = self._contact_keys[code]
            record = self.contacts.get(key)
            if record is None:
                self.contacts[key] = ContactRecord(now, now, 1)
            else:
                record.last, record.steps = now, record.steps + 1

    def _contact_name(self, geom: int) -> str:
        """A geom's body, or the geom itself for the world body's (walls: ``wall_<name>``)."""
        body = self.model.geom_bodyid[geom]
        return self.model.geom(geom).name if body == 0 else self.model.body(body).name

    def _apply_base(self, dt: float) -> None:
        linear, angular = self.drive.update(self.time + dt, dt)
        yaw = self._qpos_array[self._yaw_qpos]
        ctrl, (x, y, turn) = self._ctrl_array, self._base_servo
        ctrl[x], ctrl[y], ctrl[turn] = linear * math.cos(yaw), linear * math.sin(yaw), angular

    def _apply_trajectory(self, handle: TrajectoryHandle, dt: float) -> None:
        desired, _ = handle.trajectory.desired(self.time + dt)
        self._ctrl_array[self._controller_index[handle.controller][0]] = desired
        handle.desired = desired

    def _judge(self, name: str, handle: TrajectoryHandle) -> None:
        _, qpos, dof = self._controller_index[name]
        handle.actual = self._qpos_array[qpos]
        handle.velocity = self._qvel_array[dof]
        outcome = handle.trajectory.check(self.time, handle.actual, handle.velocity)
        if outcome is not None:
            if not outcome.ok:
                self._hold(name)
            self._active[name] = None
            handle.finish(outcome)

    def _hold(self, controller: str) -> None:
        """The controller's joints hold where they are."""
        servo, qpos, _ = self._controller_index[controller]
        self.data.ctrl[servo] = self.data.qpos[qpos]

    # --- controllers ----------------------------------------------------------------------------
    def start_trajectory(
        self,
        controller: str,
        joint_names: list[str],
        points: list[TrajectoryPoint],
        path_tolerance: dict | None = None,
        goal_tolerance: dict | None = None,
        goal_time_tolerance: float = 0.0,
    ) -> TrajectoryHandle | Outcome:
        """Start a trajectory (replacing the controller's current one) or return why not."""
        spec = self.controllers[controller]
        names = list(path_tolerance or {}) + list(goal_tolerance or {})
        rejection = validate_trajectory(spec, joint_names, points, names)
        if rejection is not None:
            return rejection
        with self.lock:
            current = self.data.qpos[self._controller_index[controller][1]]
            trajectory = ActiveTrajectory.start(
                spec,
                joint_names,
                points,
                self.time,
                current,
                path_tolerance,
                goal_tolerance,
                goal_time_tolerance,
            )
            self.cancel(controller)
            handle = TrajectoryHandle(controller, trajectory)
            self._active[controller] = handle
            return handle

    def cancel(self, controller: str) -> None:
        """Stop a controller's trajectory where the joints are now."""
        with self.lock:
            handle = self._active[controller]
            if handle is not None:
                self._active[controller] = None
                self._hold(controller)
                handle.finish(PREEMPTED)

    # --- state ----------------------------------------------------------------------------------
    def joint_state(self) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
        """Names, positions, velocities and efforts of every robot joint with a controller."""
        with self.lock:
            positions = self.data.qpos[self._joint_qpos].copy()
            velocities = self.data.qvel[self._joint_dof].copy()
            efforts = self.data.qfrc_actuator[self._joint_dof].copy()
        return self.joint_names, positions, velocities, efforts

    def base_pose(self) -> tuple[float, float, float]:
        """Ground truth (x, y, yaw) of base_footprint in the world (map) frame."""
        return tuple(float(self.data.qpos[self._qpos[j]]) for j in BASE_JOINTS)

    def base_velocity(self) -> tuple[float, float]:
        """Measured forward and angular velocity of the base."""
        yaw = self._qpos_array[self._yaw_qpos]
        vx, vy, wz = self._qvel_array[self._base_dof].tolist()
        return vx * math.cos(yaw) + vy * math.sin(yaw), wz

    def scan(self) -> np.ndarray:
        with self.lock:
            return self.laser.scan(self.data, self.laser_noise, self.rng)

    # --- ground truth and scene control (tests and reports) --------------------------------------
    def model_names(self) -> list[str]:
        return [ROBOT_NAME, *self.world.object_bodies.values()]

    def model_pose(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """World position, (w, x, y, z) quaternion, linear and angular velocity of a model."""
        body = "base_footprint" if name == ROBOT_NAME else name
        if body != "base_footprint" and name not in self.world.object_bodies.values():
            raise KeyError(f"unknown model {name!r}; models: {self.model_names()}")
        with self.lock:
            view = self.data.body(body)
            velocity = np.zeros(6)
            mujoco.mj_objectVelocity(
                self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, view.id, velocity, 0
            )
            return view.xpos.copy(), view.xquat.copy(), velocity[3:].copy(), velocity[:3].copy()

    def set_model_pose(self, name: str, position, quaternion) -> None:
        """Teleport a model (the robot: its planar pose from position x, y and the yaw)."""
        with self.lock:
            if name == ROBOT_NAME:
                w, x, y, z = quaternion
                yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
                before = self.base_pose()
                for joint, value in zip(BASE_JOINTS, (position[0], position[1], yaw), strict=True):
                    self.data.qpos[self._qpos[joint]] = value
                    self.data.qvel[self._dof[joint]] = 0.0
                self.drive.stop()
                self.odometry.follow_teleport(before, self.base_pose())
                self._carry_attached(before, self.base_pose())
            elif name in self.world.object_bodies.values():
                joint = self.model.joint(f"{name}_joint")
                self.data.qpos[joint.qposadr[0] : joint.qposadr[0] + 7] = [*position, *quaternion]
                self.data.qvel[joint.dofadr[0] : joint.dofadr[0] + 6] = 0.0
            else:
                raise KeyError(f"unknown model {name!r}; models: {self.model_names()}")
            mujoco.mj_forward(self.model, self.data)

    def _carry_attached(self, before, after) -> None:
        """Objects welded to the gripper move with a teleported robot (as if carried)."""
        turn = after[2] - before[2]
        c, s = math.cos(turn), math.sin(turn)
        rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        spin = np.array([math.cos(turn / 2), 0.0, 0.0, math.sin(turn / 2)])
        for body, weld in self.world.welds.items():
            if not self.data.eq_active[self.model.equality(weld).id]:
                continue
            joint = self.model.joint(f"{body}_joint")
            address = joint.qposadr[0]
            position = self.data.qpos[address : address + 3].copy()
            position[:2] -= before[:2]
            self.data.qpos[address : address + 3] = rotation @ position + [*after[:2], 0.0]
            quaternion = np.zeros(4)
            mujoco.mju_mulQuat(quaternion, spin, self.data.qpos[address + 3 : address + 7].copy())
            self.data.qpos[address + 3 : address + 7] = quaternion
            self.data.qvel[joint.dofadr[0] : joint.dofadr[0] + 6] = 0.0

    def reset(self) -> None:
        """Back to the scenario's start; sim time keeps running (tf and actionlib stay sane)."""
        with self.lock:
            now = self.data.time
            before = self.base_pose()
            for controller in self.controllers:
                self.cancel(controller)
            for body in self.world.welds:
                self.world.detach(self.data, body)
            self.world.reset(self.data)
            self.data.time = now
            self.drive.stop()
            self.odometry.follow_teleport(before, self.base_pose())

    def attach(
        self, model_1: str, link_1: str, model_2: str, link_2: str, hold: bool = True
    ) -> tuple[bool, str]:
        """gazebo_ros_link_attacher's attach: the robot's gripper and an object, either order.
        ``hold`` false (a slipping-grasp fault) checks the request and welds nothing."""
        pair = {(model_1, link_1), (model_2, link_2)}
        robot = [p for p in pair if p[0] == ROBOT_NAME]
        held = [p for p in pair if p[0] != ROBOT_NAME]
        if len(robot) != 1 or len(held) != 1:
            return False, f"attach needs {ROBOT_NAME!r} and one object, got {sorted(pair)}"
        if robot[0][1] not in (ATTACH_LINK, "arm_7_link", "gripper_grasping_frame"):
            return False, f"the robot attaches at {ATTACH_LINK!r}, not {robot[0][1]!r}"
        if held[0][0] not in self.world.welds:
            return False, f"unknown object {held[0][0]!r}; objects: {sorted(self.world.welds)}"
        self._slipping(not hold)
        if not hold:
            return True, f"{held[0][0]} not attached to {ATTACH_LINK}: the grasp slips (a fault)"
        with self.lock:
            self.world.attach(self.data, held[0][0])
        return True, f"{held[0][0]} attached to {ATTACH_LINK}"

    def _slipping(self, slipping: bool) -> None:
        """A slipping grasp's fingers let what they hold slide out, until the next attach or
        detach."""
        with self.lock:
            self.model.geom_friction[self._finger_geoms, 0] = (
                SLIP_FRICTION if slipping else self._finger_friction
            )

    def detach(self, model_1: str, link_1: str, model_2: str, link_2: str) -> tuple[bool, str]:
        """Detach always works for a known object (a no-op if it was not attached)."""
        names = [m for m in (model_1, model_2) if m in self.world.welds]
        if not names:
            return False, f"no known object in ({model_1!r}, {model_2!r})"
        self._slipping(False)
        with self.lock:
            for name in names:
                self.world.detach(self.data, name)
        return True, f"{', '.join(names)} detached"
