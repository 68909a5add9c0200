"""What the ObjectsManipulator asks of the robot (``ArmInterface``: the ROS side is
adapters.arm_controller, the bare simulator's test_support.direct_arm), and its error. No ROS."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from tiago_routine.errors import TiagoRoutineError
from tiago_routine.operations.trajectory_timing import TimedTrajectory
from tiago_routine.util.depth_image import DepthFrame


class ManipulationError(TiagoRoutineError):
    """A pick or place that cannot be done, or did not verifiably happen; says why."""


class ArmInterface(Protocol):
    """What the manipulator needs from the robot (ROS or a bare simulator)."""

    def joint_positions(self, names: tuple[str, ...]) -> np.ndarray: ...
    # without wait: running until wait_execution (which raises what execute would have)
    def execute(
        self, joints: tuple[str, ...], trajectory: TimedTrajectory, wait: bool = True
    ) -> None: ...
    def wait_execution(self) -> None: ...
    # the fingers' positions when waited for, None without wait (until wait_gripper); the
    # move takes ``duration`` s (a closing gripper stalls on what it holds before)
    def move_gripper(
        self, position: float, duration: float, wait: bool = True
    ) -> np.ndarray | None: ...
    def wait_gripper(self) -> np.ndarray: ...
    def attach(self, object_name: str) -> None: ...
    def detach(self, object_name: str) -> None: ...
    def scan_points(self) -> np.ndarray: ...
    def heading_in(self, frame: str) -> float | None: ...
    # a fresh depth frame (every stride-th pixel) placed in the base frame
    def depth_frame(self, stride: int) -> DepthFrame: ...
    # the head camera's optical axis at a point of the base frame, waited for
    def look_at(self, point: np.ndarray) -> None: ...
    def preempted(self) -> bool: ...
