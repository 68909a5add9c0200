"""MotionRunner: runs the manipulator's planned motions on the arm (``ArmInterface``), timed
within the arm's limits, and keeps the route they make from home: a restarted Node C backs
out along it. Moves the gripper at the fingers' speed. No ROS.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from tiago_routine.errors import Preempted, TiagoRoutineError
from tiago_routine.operations.arm_interface import ArmInterface, ManipulationError
from tiago_routine.operations.arm_route import Motion
from tiago_routine.operations.manipulation_planner import ManipulationPlanner
from tiago_routine.operations.manipulation_settings import ManipulationConfig
from tiago_routine.operations.trajectory_timing import time_parameterize

HOME_TOLERANCE = 0.05  # rad or m: an arm this near home is home (the route ends there)
# s: the shortest finger move commanded; longer ones take their travel at the description's
# finger speed (0.05 m/s: 0.9 s fully open to closed)
GRIPPER_MIN_TIME = 0.3


class MotionRunner:
    """``timed(seconds)`` is told each trajectory's duration; ``on_route(route)`` each change
    of the route (Node C records it)."""

    def __init__(
        self,
        arm: ArmInterface,
        config: ManipulationConfig,
        planner: ManipulationPlanner,
        feedback: Callable[[str], None],
        timed: Callable[[float], None],
        on_route: Callable[[list[Motion]], None],
    ) -> None:
        self.arm = arm
        self.config = config
        self.planner = planner
        self.feedback = feedback
        self.timed = timed
        self.on_route = on_route
        self._route: list[Motion] = []
        self._running: Motion | None = None  # a motion ``run`` left running

    @property
    def route(self) -> list[Motion]:
        """The motions run since the arm last left home: the way back for a restarted Node C."""
        return self._route

    @route.setter
    def route(self, route: list[Motion]) -> None:
        self._route = list(route)
        self.on_route(self._route)

    def current(self) -> np.ndarray:
        """The arm's joint positions (the config's joints)."""
        return np.asarray(self.arm.joint_positions(self.config.joints), float)

    def check_preempt(self) -> None:
        if self.arm.preempted():
            raise Preempted("preempted by the client")

    def run(self, motion: Motion, record: bool = True, wait: bool = True) -> None:
        """Time and execute ``motion``; with ``record`` it joins the route first (a Node C
        killed during it finds the way back), and an arm home ends the route. Without
        ``wait`` it runs on until ``finish``."""
        self.check_preempt()
        self.feedback(motion.status)
        planner = self.planner
        velocity, acceleration = (
            planner.transit_limits
            if motion.transit
            else (planner.max_velocity, planner.max_acceleration)
        )
        trajectory = time_parameterize(
            motion.waypoints,
            velocity,
            acceleration,
            self.config.sample_period,
            stop_at_waypoints=not motion.dense,
        )
        if len(trajectory.times) < 2:
            return  # already there (controllers refuse a trajectory without points)
        if record:
            self.route = [*self.route, motion]
        self.timed(trajectory.duration)
        self._running = motion
        try:
            self.arm.execute(self.config.joints, trajectory, wait=False)
        except Preempted:
            raise
        except TiagoRoutineError as error:
            raise ManipulationError(f"{motion.status}: {error}") from error
        if wait:
            self.finish()

    def finish(self) -> None:
        """Until the motion ``run`` left running has ended (a preemption stops it)."""
        motion, self._running = self._running, None
        if motion is None:
            return
        try:
            self.arm.wait_execution()
        except Preempted:
            raise
        except TiagoRoutineError as error:
            raise ManipulationError(f"{motion.status}: {error}") from error
        if np.abs(motion.waypoints[-1] - self.config.home).max() <= HOME_TOLERANCE:
            self.route = []

    def stop_running(self) -> None:
        """After a failure elsewhere: the motion left running ends (or stops, preempted)
        before the error goes on; its own failure is only reported."""
        try:
            self.finish()
        except TiagoRoutineError as error:
            self.feedback(f"stopping the arm: {error}")

    def gripper(
        self, position: float, wait: bool = True, fingers: np.ndarray | None = None
    ) -> np.ndarray | None:
        """Fingers to ``position`` at their speed, from ``fingers`` when the caller has just
        read them."""
        if fingers is None:
            fingers = self.arm.joint_positions(self.config.finger_joints)
        travel = float(np.max(np.abs(fingers - position)))
        duration = max(GRIPPER_MIN_TIME, travel / self.planner.finger_speed)
        return self.arm.move_gripper(position, duration, wait)
