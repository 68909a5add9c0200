"""The manipulator's ArmInterface on a bare Simulation (no ROS): its pick and place run
against real MuJoCo physics and the bridge's own trajectory controllers."""

from __future__ import annotations

import mujoco
import numpy as np

from sim_bridge.constants import ROBOT_NAME
from sim_bridge.tiago import robot_description_xml
from sim_bridge.trajectory import TrajectoryPoint
from tiago_routine.errors import TiagoRoutineError
from tiago_routine.operations.head_pointing import HeadPointing
from tiago_routine.operations.trajectory_timing import TimedTrajectory
from tiago_routine.util.depth_image import DepthFrame
from tiago_routine.util.names import BASE_FRAME, CAMERA_FRAME, MAP_FRAME, TORSO_FRAME
from tiago_routine.util.planar import scan_points

CONTROLLERS = {
    "torso_controller": ("torso_lift_joint",),
    "arm_controller": tuple(f"arm_{i}_joint" for i in range(1, 8)),
}
GRIPPER = ("gripper_right_finger_joint", "gripper_left_finger_joint")
HEAD = ("head_1_joint", "head_2_joint")
HEAD_MOVE = 0.5  # s: a look's move, as the head controller's client times a short one
HEAD_AT_TARGET = 0.02  # rad: the head controller's goal tolerance
LASER_X = 0.202  # base_laser_link in base_footprint (robot.md §5)


def optical_in_base(data) -> tuple[np.ndarray, np.ndarray]:
    """The head camera's optical frame in base_footprint (rotation, origin), as tf gives it."""
    base, optical = data.body(BASE_FRAME), data.body(CAMERA_FRAME)
    base_rotation = base.xmat.reshape(3, 3)
    return (
        base_rotation.T @ optical.xmat.reshape(3, 3),
        base_rotation.T @ (optical.xpos - base.xpos),
    )


class DirectArmError(TiagoRoutineError):
    """A trajectory or an attach the simulator refused or did not finish."""


class DirectArm:
    """``camera`` (a sensors.CameraRenderer of the same world) gives the manipulator its depth
    frames; without one it has none, as Node C with the camera down."""

    def __init__(self, sim, camera=None) -> None:
        self.sim = sim
        self.camera = camera
        self.attached: list[str] = []
        self._gripper = None  # the last gripper trajectory's handle, until waited for
        self._running = None  # execute's handles and time limit, until waited for
        self._pointing = None  # HeadPointing on the simulator's model, at the first look

    def joint_positions(self, names) -> np.ndarray:
        joint_names, positions, _, _ = self.sim.joint_state()
        return np.array([positions[joint_names.index(n)] for n in names])

    def _wait(self, handles, limit: float) -> None:
        end = self.sim.time + limit
        while any(not h.done.is_set() for h in handles) and self.sim.time < end:
            self.sim.step(10)
        for h in handles:
            if not h.done.is_set() or not h.outcome.ok:
                raise DirectArmError(f"trajectory failed: {h.outcome}")

    def execute(self, joints, trajectory: TimedTrajectory, wait: bool = True) -> None:
        """The controllers start; the simulation runs in the waits (this one's, with
        ``wait``, or ``wait_execution``)."""
        handles = []
        for controller, names in CONTROLLERS.items():
            index = [joints.index(n) for n in names]
            points = [
                TrajectoryPoint(tuple(p[index]), tuple(v[index]), float(t))
                for t, p, v in zip(
                    trajectory.times[1:],
                    trajectory.positions[1:],
                    trajectory.velocities[1:],
                    strict=True,
                )
            ]
            handle = self.sim.start_trajectory(controller, list(names), points)
            if not hasattr(handle, "done"):
                raise DirectArmError(f"{controller} refused the trajectory: {handle.message}")
            handles.append(handle)
        self._running = (handles, trajectory.duration + 3.0)
        if wait:
            self.wait_execution()

    def wait_execution(self) -> None:
        if self._running is not None:
            handles, limit = self._running
            self._running = None
            self._wait(handles, limit)

    def move_gripper(
        self, position: float, duration: float, wait: bool = True
    ) -> np.ndarray | None:
        self._gripper = self.sim.start_trajectory(
            "gripper_controller",
            list(GRIPPER),
            [TrajectoryPoint((position, position), (0.0, 0.0), duration)],
        )
        return self.wait_gripper() if wait else None

    def wait_gripper(self) -> np.ndarray:
        """At once when the last move was waited for (or there was none)."""
        if self._gripper is not None:
            end = self.sim.time + 3.0
            while not self._gripper.done.is_set() and self.sim.time < end:
                self.sim.step(10)
            self._gripper = None
            self.sim.step(100)  # the fingers settle
        return self.joint_positions(GRIPPER)

    def attach(self, name: str) -> None:
        ok, reason = self.sim.attach(ROBOT_NAME, "arm_7_link", name, "link")
        if not ok:
            raise DirectArmError(reason)
        self.attached.append(name)

    def detach(self, name: str) -> None:
        ok, reason = self.sim.detach(ROBOT_NAME, "arm_7_link", name, "link")
        if not ok:
            raise DirectArmError(reason)
        if name in self.attached:  # as the bridge's: detaching what is not attached is a no-op
            self.attached.remove(name)

    def scan_points(self) -> np.ndarray:
        ranges = self.sim.scan()
        spec = self.sim.laser.spec
        points = scan_points(ranges, spec.angle_min, spec.angle_increment)
        return points + np.array([LASER_X, 0.0])

    def heading_in(self, frame: str) -> float | None:
        """The base's true yaw (the map is the world frame here; localization's estimate is
        within 0.1 deg of it)."""
        return self.sim.base_pose()[2] if frame == MAP_FRAME else None

    def depth_frame(self, stride: int) -> DepthFrame:
        if self.camera is None:
            raise DirectArmError("no camera")
        depth = self.camera.depth(self.sim.data)
        rotation, origin = optical_in_base(self.sim.data)
        return DepthFrame(depth, self.camera.intrinsics(), rotation, origin).strided(stride)

    def look_at(self, point: np.ndarray) -> None:
        """As the head controller's client: the pan and tilt of HeadPointing, no move when
        the head is already there."""
        if self._pointing is None:  # on the description, as the head controller's client
            self._pointing = HeadPointing(mujoco.MjModel.from_xml_string(robot_description_xml()))
        base, torso = self.sim.data.body(BASE_FRAME), self.sim.data.body(TORSO_FRAME)
        in_world = base.xmat.reshape(3, 3) @ np.asarray(point, float) + base.xpos
        local = torso.xmat.reshape(3, 3).T @ (in_world - torso.xpos)
        pan, tilt = self._pointing.look_at(local)
        if np.abs(self.joint_positions(HEAD) - [pan, tilt]).max() <= HEAD_AT_TARGET:
            return
        handle = self.sim.start_trajectory(
            "head_controller", list(HEAD), [TrajectoryPoint((pan, tilt), (0.0, 0.0), HEAD_MOVE)]
        )
        self._wait([handle], HEAD_MOVE + 2.0)

    def preempted(self) -> bool:
        return False
