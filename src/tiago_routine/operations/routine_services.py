"""What the routine asks of the robot (``RoutineServices``, which Node A implements on ROS),
Node B's answer as the routine keeps it (``Detections``), and the step errors. No ROS."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from tiago_routine.errors import TiagoRoutineError
from tiago_routine.util.circle import Circle


class StepError(TiagoRoutineError):
    """A navigation, detection, pick or place step failed; the message says why."""


class CrossingError(StepError):
    """A crossing pose round the pick-up table could not be reached."""


class ServerLostError(StepError):
    """A server went away mid-goal (its node died; the launch respawns it)."""


@dataclass
class Detections:
    """Node B's answer: ``raw`` goes to Node C as it is; ``positions`` are map (x, y) by id;
    ``frame_in_map`` is the planar map pose of the frame ``raw`` is in (for the proxy)."""

    raw: Any
    positions: dict[int, tuple[float, float]]
    message: str = ""
    frame_in_map: tuple[float, float, float] | None = None


Passed = Callable[[float, float, float], bool]  # of the robot's x, y, yaw


class RoutineServices(Protocol):
    # passed: (x, y) is a waypoint, passed once passed(robot's x, y, yaw) holds: return then,
    # the robot driving on (the next call is a navigate; the others first wait until the
    # robot has stopped there)
    def navigate(
        self, x: float, y: float, yaw: float, label: str, passed: Passed | None = None
    ) -> None: ...
    def scan_circles(self) -> list[Circle]: ...
    def where(self) -> tuple[float, float, float] | None: ...  # the robot's map pose, if known
    # the navigation's plan from where the robot is to (x, y): points, None when it has none
    def plan_to(self, x: float, y: float) -> list[tuple[float, float]] | None: ...
    def detect(self, expected_ids: tuple[int, ...] = ()) -> Detections: ...
    # remembered: tags seen from earlier views, not in this one; they join the planning scene
    def pick(self, target: int, detections: Detections, remembered: tuple[int, ...]) -> None: ...
    def place(self, target: int) -> None: ...
    def detect_tables(self, circles: list[Circle]) -> dict[str, Circle]: ...
    # the bodies the depth camera sees on the pick-up table's top with none of these tags
    # (map x, y) on them; raises StepError
    def unexplained(self, tags: list[tuple[float, float]]) -> list[tuple[float, float, float]]: ...
    def wall_clearance(self, x: float, y: float) -> float: ...
    def route_costs(
        self,
        origin: tuple[float, float] | None,
        points: list[tuple[float, float]],
        obstacles: list[tuple[float, float, float]],
    ) -> list[float]: ...
    def status(self, text: str) -> None: ...
    def sim_time(self) -> float: ...
