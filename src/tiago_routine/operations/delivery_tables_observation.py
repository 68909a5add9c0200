"""The extra part's observation: where the delivery tables stand and which is which.

The robot drives to the observation poses in turn and scans from each, gathering the circles
the laser sees, until Node B's colours tell the tables apart (the next pose only while a
table is missing). A pose that cannot be reached is scanned from where the robot stopped near
it, else replaced by a spare spot with the same heading. With tables still missing (out of
the laser's field, or hidden behind another table) the robot looks again: turned round on
the spot, then from the spare spots both ways; never twice from the same pose. No ROS.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from tiago_routine.operations.routine_services import RoutineServices, StepError
from tiago_routine.operations.routine_settings import RoutineConfig
from tiago_routine.util.circle import Circle
from tiago_routine.util.planar import near_pose

Pose = tuple[float, float, float]  # x, y, yaw (map)
SAME_SPOT = 0.05  # m: two poses this near stand at the same spot
# m: a robot stopped this near an observation spot it could not reach (a table on it) scans
# from where it stands, turned to the spot's heading: the view is much the same, and one
# randomized scene had a table on the first spot and on both spare spots
NEAR_SPOT = 1.5


class TablesNotFoundError(StepError):
    """Every look was made and the tables are still not told; ``last`` says why the last
    look failed."""

    def __init__(self, last: StepError) -> None:
        super().__init__(f"delivery tables not found: {last}")
        self.last = last


class DeliveryTablesObservation:
    """One observation: ``run`` drives and scans until the tables are told.

    ``navigate(x, y, yaw, label)`` drives the robot (the routine's, which keeps its record of
    the legs); ``circles`` and ``scanned`` hold what the scans saw and where from."""

    def __init__(
        self,
        services: RoutineServices,
        config: RoutineConfig,
        navigate: Callable[[float, float, float, str], None],
    ) -> None:
        self.services = services
        self.config = config
        self.navigate = navigate
        self.circles: list[Circle] = []
        self.scanned: list[Pose] = []

    def run(self) -> dict[str, Circle]:
        """The tables by colour; raises StepError when the first pose and its spares cannot
        be scanned from, TablesNotFoundError when no look told them."""
        spares = list(self.config.observation_alternatives)
        unreachable: list[tuple[float, float]] = []
        spot = None
        for x, y, yaw in self.config.observation:
            if spot is not None and (x, y) in unreachable:
                x, y = spot[:2]  # turn where the last scan was made
            try:
                spot = self._look(x, y, yaw, spares, unreachable)
            except StepError as error:
                if spot is None:
                    raise
                missing = error  # what the scans so far hold may still do
                continue
            try:
                return self.services.detect_tables(self.circles)
            except StepError as error:
                missing = error
        return self._look_again(spot, spares, missing)

    def _look(self, x: float, y: float, yaw: float, spares: list, unreachable: list) -> Pose:
        """Scan from (x, y, yaw), or from the next spare spot with that heading; the pose
        scanned from. Spots that could not be reached join ``unreachable``."""
        while True:
            try:
                self._scan_from(x, y, yaw)
                return x, y, yaw
            except StepError as error:
                unreachable.append((x, y))
                near = self._scan_near(x, y, yaw)
                if near is not None:
                    return near
                if not spares:
                    raise
                self.services.status(f"observation pose unreachable ({error}); another")
                x, y = spares.pop(0)

    def _scan_near(self, x: float, y: float, yaw: float) -> Pose | None:
        """After the spot (x, y) could not be reached: the pose scanned from where the robot
        stopped, turned to ``yaw`` (or as it stands, when too near what stopped it to turn),
        when that is within NEAR_SPOT of the spot; else None."""
        where = self.services.where()
        if where is None or math.hypot(where[0] - x, where[1] - y) > NEAR_SPOT:
            return None
        self.services.status(
            f"observation spot ({x:.2f}, {y:.2f}) unreachable; scanning from where the robot "
            f"stopped ({where[0]:.2f}, {where[1]:.2f})"
        )
        sx, sy, syaw = where
        try:
            self.navigate(sx, sy, yaw, "observation")
            syaw = yaw
        except StepError as error:
            self.services.status(f"no turn there ({error}); scanning as it stands")
        try:
            self._scan(sx, sy, syaw)
        except StepError:
            return None
        return sx, sy, syaw

    def _scan_from(self, x: float, y: float, yaw: float) -> None:
        """Drive to (x, y, yaw) and add the circles its scans see."""
        self._check_spot(x, y)
        self.navigate(x, y, yaw, "observation")
        self._scan(x, y, yaw)

    def _scan(self, x: float, y: float, yaw: float) -> None:
        """Add what the scans from the pose (x, y, yaw) the robot stands at see."""
        self.circles += self.services.scan_circles()
        self.scanned.append((x, y, yaw))

    def _check_spot(self, x: float, y: float) -> None:
        """Raises StepError when a circle the scans saw stands within the navigation's lethal
        radius of the spot (x, y): move_base would drive there and recover for ~10 s before
        it refused the goal."""
        for c in self.circles:
            gap = math.hypot(c.x - x, c.y - y) - c.radius
            if gap < self.config.table.wall_clearance:
                raise StepError(
                    f"a circle seen at ({c.x:.2f}, {c.y:.2f}) is {gap:.2f} m from the spot "
                    f"({x:.2f}, {y:.2f})"
                )

    def _look_again(self, spot: Pose, spares: list, error: StepError) -> dict[str, Circle]:
        x, y, yaw = spot
        headings = [h for *_, h in self.config.observation]
        looks = [(x, y, math.remainder(yaw + math.pi, math.tau))]
        looks += [(sx, sy, h) for sx, sy in spares for h in headings]
        for look in looks:
            if any(near_pose(look, done, SAME_SPOT) for done in self.scanned):
                continue  # seen already (turned round to the first heading, say)
            self.services.status(
                f"extra part: {error}; looking again from ({look[0]:.2f}, {look[1]:.2f})"
            )
            try:
                self._scan_from(*look)
                return self.services.detect_tables(self.circles)
            except StepError as again:
                error = again
        raise TablesNotFoundError(error)
