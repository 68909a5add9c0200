"""Round the pick-up table: which corners to cross and where their crossing poses stand (the
original's N poses of the navigation tree, computed here because the table is found, not
prefixed; the routine visits each as a node of its tree), the rule for passing one without a
stop, and leaving the table towards the delivery half. No ROS.

move_base's map has no table (it is furniture the sensors find), so a plan from one side to
another may cut a corner; the crossings keep the way round it clear by the navigation's lethal
radius.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

from tiago_routine.operations.approach_poses import (
    SIDES,
    Approach,
    corner_pose,
    side_route,
    table_distance,
)
from tiago_routine.operations.routine_services import (
    CrossingError,
    Passed,
    RoutineServices,
    StepError,
)
from tiago_routine.operations.routine_settings import RoutineConfig

PASS_HEADING = 0.5  # rad: a waypoint is passed heading this near the way on (the local
# planner drives on curving below 0.7; beyond, it stops to turn on the spot)
AWAY = "east"  # the delivery half lies east of the table: arriving from there is arriving east

Navigate = Callable[..., None]  # (x, y, yaw, label, passed=None): the routine's navigate
# (corner, x, y, towards): the routine's visit of a crossing pose at (x, y), passed heading for
# ``towards``, the next pose's (x, y)
Cross = Callable[[str, float, float, tuple[float, float]], None]


def waypoint(
    config: RoutineConfig, x: float, y: float, towards: tuple[float, float] | None = None
) -> Passed:
    """When the waypoint (x, y) counts as passed: within ``pass_radius`` of it and, when
    the next pose ``towards`` is known, heading for it (within PASS_HEADING) with the
    straight way there clear of the pick-up table by the navigation's lethal radius (passed
    early where the way turns, the robot turns on while the next goal is planned and cuts
    the table's corner)."""
    table = config.table

    def passed(rx: float, ry: float, ryaw: float) -> bool:
        if math.hypot(rx - x, ry - y) > config.pass_radius:
            return False
        if towards is None:
            return True
        bearing = math.atan2(towards[1] - ry, towards[0] - rx)
        return (
            abs(math.remainder(bearing - ryaw, math.tau)) <= PASS_HEADING
            and table_distance(table, (rx, ry), towards) >= table.wall_clearance
        )

    return passed


class TableCrossing:
    """Which side of the pick-up table the robot is at (``side``: "" before the table), and
    the ways round it; ``navigate`` drives to a pose (the routine's, which records the legs),
    ``cross`` passes a crossing pose (the routine's, which visits it as a tree node)."""

    def __init__(
        self, services: RoutineServices, config: RoutineConfig, navigate: Navigate, cross: Cross
    ) -> None:
        self.services = services
        self.config = config
        self.navigate = navigate
        self.cross = cross
        self.side = ""

    def go_to_side(self, side: str, pose: Approach, label: str) -> None:
        """Round the table's corners from the current side to ``side`` (the other way round
        if a crossing pose cannot be reached: a gap beside a wall can be too narrow for the
        marks the sensors left), then to ``pose``."""
        start = self.side or self.config.first_side
        if not (start == AWAY and self._clear_way(pose)):
            try:
                self._cross(side_route(start, side), pose)
            except CrossingError as error:
                self.services.status(f"{error}; round the table's other end")
                self._cross(side_route(start, side, other_way=True), pose)
        self.navigate(pose.x, pose.y, pose.yaw, label)
        self.side = side

    def leave(self, towards: tuple[float, float], here: tuple[float, float] | None) -> None:
        """From a side of the pick-up table towards the delivery half (``towards``; the robot
        stands at ``here``): past the first corner of the cheaper way round (to it, then the
        planner's route on with the table marked), or of the other if it cannot be reached
        (move_base plans the rest; with neither corner it plans it all). Leaving by the
        nearer corner alone can send the robot round the table's far end and a cone."""
        if self.side in SIDES and self.side != AWAY:
            table = self.config.table
            corners = [side_route(self.side, AWAY, other_way)[0] for other_way in (False, True)]
            poses = {c: corner_pose(table, c, self.services.wall_clearance) for c in corners}
            here = here or (table.x, table.y)
            # from ``towards`` to both corners at once: the planner's costs are symmetric
            onward = self.services.route_costs(
                towards, [poses[c] for c in corners], [self.table_disc()]
            )
            cost = {c: math.dist(here, poses[c]) + o for c, o in zip(corners, onward, strict=True)}
            for corner in sorted(corners, key=cost.get):
                try:
                    self.cross(corner, *poses[corner], towards)
                    break
                except StepError as error:
                    self.services.status(f"{error}; leaving the table another way")
        self.side = AWAY

    def table_disc(self) -> tuple[float, float, float]:
        """The pick-up table as a disc (x, y, radius) for route costs."""
        table = self.config.table
        return table.x, table.y, table.half

    def _clear_way(self, pose: Approach) -> bool:
        """Whether the navigation's plan to ``pose`` keeps the navigation's clearance from
        the pick-up table (which its map does not have): then the crossing poses are not
        needed. From the delivery half the plan through the north passage comes down to the
        north side with the table ahead; a crossing on the way would cost a stop and two
        turns."""
        points = self.services.plan_to(pose.x, pose.y)
        if not points:
            return False
        table = self.config.table
        return all(
            table_distance(table, a, b) >= table.wall_clearance
            for a, b in itertools.pairwise(points)
        )

    def _cross(self, corners: list[str], towards: Approach) -> None:
        table, clearance = self.config.table, self.services.wall_clearance
        points = [corner_pose(table, c, clearance) for c in corners]
        for k, (cx, cy) in enumerate(points):
            following = points[k + 1] if k + 1 < len(points) else (towards.x, towards.y)
            try:
                self.cross(corners[k], cx, cy, following)
            except StepError as error:
                raise CrossingError(str(error)) from error
