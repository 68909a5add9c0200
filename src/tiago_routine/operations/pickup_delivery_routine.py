"""The pick-up and delivery routine (the original's NodeA logic), on plain services.

The navigation tree is built from the human's order: the corridor exit, then one branch per
object in order — its pick-up pose P, the extra part's observation poses O (while the tables are
not known yet) and its delivery pose D. A depth-first visit drives to each step and runs the
step's routine; a failed pick prunes the object's branch (it cannot be delivered) and the
routine goes on with the next. Pick-up and delivery poses are resolved when visited: P from
where the tag of the object was seen (the table is surveyed side by side until it is); the
crossing poses round the table's corners on the way (``N`` steps, heading for the next pose)
join the tree above the step being visited as they are passed, so the tree and the report's
steps end as the original's figure draws them. D from the table of the object's colour
(the extra part's detection, or config) and the free side of it.
Nothing here talks to ROS: ``RoutineServices`` does (nodes/node_a.py).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from contextlib import contextmanager

from tiago_routine.models.navigation_models import (
    Heading,
    NavigationStep,
    PoseKind,
    heading_towards,
)
from tiago_routine.models.object_catalog import ObjectCatalog
from tiago_routine.models.objects_models import DeliveryTable, delivery_tables
from tiago_routine.models.routine_report import ObjectReport, RoutineReport
from tiago_routine.operations.approach_poses import (
    PICK_SHIFT,
    Approach,
    delivery_approaches,
    pick_approach,
    pick_approaches,
    pick_sides,
)
from tiago_routine.operations.delivery_tables_observation import (
    DeliveryTablesObservation,
    TablesNotFoundError,
)
from tiago_routine.operations.navigation_tree import VisitPosition, build_tree
from tiago_routine.operations.routine_services import (
    Detections,
    Passed,
    RoutineServices,
    ServerLostError,
    StepError,
)
from tiago_routine.operations.routine_settings import RoutineConfig
from tiago_routine.operations.table_crossing import TableCrossing, waypoint
from tiago_routine.operations.table_knowledge import TableKnowledge
from tiago_routine.util.circle import Circle
from tiago_routine.util.planar import near_pose
from tiago_routine.util.tree import Tree

CONE_MERGE = 0.15  # m: obstacle circles nearer than this are one
# m: a robot this far along the edge from an object's pick-up pose (at the survey pose) picks
# from where it stands (the default scene's blue hexagon, 0.27 m left of the survey pose:
# picked; the shift cost 7 s); after a failed pick the robot moves in line (PICK_SHIFT)
REACH_SHIFT = 0.35
# m: delivery poses at least this clear of walls and obstacles (0.17 beyond the footprint) are
# ranked by their route (there and on to the next pick-up) rather than by clearance: the
# clearest side of the red table was its north one, 16 s round the divider from the
# observation spot where the south one was 5 s away
DOCK_CLEARANCE = 0.45


class PickupDeliveryRoutine:
    def __init__(
        self,
        services: RoutineServices,
        config: RoutineConfig,
        catalog: ObjectCatalog,
        extra_points: bool,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.services = services
        self.config = config
        self.catalog = catalog
        self.extra_points = extra_points
        self.clock = clock
        self.crossing = TableCrossing(services, config, self._navigate, self._cross)
        self.known = TableKnowledge(config.table, catalog, config.first_side)
        self.at: tuple[float, float, float] | None = None  # the pose last reached (map)
        # The survey's detection while the robot stands where it made it and nothing was
        # picked since: a pick from the survey pose starts from it (the same sweep again from
        # the same spot cost the default scene's hexagon 3 views, ~5 s)
        self.look: Detections | None = None
        self.obstacles: list[Circle] = []  # the circles the observation's scans saw
        self.tables: dict[str, DeliveryTable] = {}
        self.report: RoutineReport | None = None
        self.tree: Tree[NavigationStep] | None = None  # as visited, the crossings in it
        self._position: VisitPosition | None = None

    # --- the visit ---------------------------------------------------------------------------
    def run(self, order: list[int]) -> RoutineReport:
        report = RoutineReport(order=list(order), extra_points=self.extra_points)
        self.report = report
        for index, tag_id in enumerate(order, start=1):
            spec = self.catalog[tag_id]
            report.objects.append(ObjectReport(tag_id, spec.name, spec.colour, index))
        if not self.extra_points:
            self.tables = delivery_tables(self.config.default_tables, self.config.table_radius)
            report.tables, report.tables_source = dict(self.config.default_tables), "config"
        self.tree = build_tree(order, self.catalog, self.config, self.extra_points)
        self._position = VisitPosition(report.steps)
        try:
            self._visit(self.tree, None, None)
        except StepError as error:  # a step nothing can replace (the corridor): stop
            report.error = str(error)
            self.services.status(f"stopped: {error}")
        return report

    def _visit(
        self,
        node: Tree[NavigationStep],
        above: Tree[NavigationStep] | None,
        following: NavigationStep | None,
    ) -> None:
        """Depth-first: this node's step, then its children's subtrees in order; a step that
        returns False prunes its subtree."""
        self._position.enter(node, above)
        if not self._execute(node.value, node.children[0].value if node.children else following):
            return
        for child in node.children:
            self._visit(child, node, following)

    def _cross(self, where: str, x: float, y: float, towards: tuple[float, float]) -> None:
        """A crossing pose at the pick-up table's corner ``where``: an N node of the tree
        (VisitPosition.crossing), passed heading for ``towards`` (the original's N rule)."""
        step = self._position.crossing(x, y, where)
        yaw = heading_towards(step, NavigationStep("next", PoseKind.CROSSING, *towards))
        self._navigate(x, y, yaw, f"crossing {where}", waypoint(self.config, x, y, towards))

    def _execute(self, step: NavigationStep, following: NavigationStep | None) -> bool:
        self.report.steps.append(step.label)
        if step.name == "S":
            return True
        if step.kind is PoseKind.CROSSING:
            yaw = step.yaw if step.heading is Heading.FIXED else heading_towards(step, following)
            with self._phase("navigation"):
                self._navigate(
                    step.x, step.y, yaw, step.label, waypoint(self.config, step.x, step.y)
                )
            self.crossing.side = self.config.first_side
            return True
        if step.kind is PoseKind.PICKUP:
            return self._pickup(step)
        if step.kind is PoseKind.OBSERVATION:
            if step.name != "O1" or self.tables:
                return True  # O1 starts it; the other O poses are visited by _observe
            try:
                self._observe()
            except StepError as error:  # nowhere to deliver anything: say so for each
                for entry in self.report.objects:
                    if not entry.delivered:
                        entry.reason = entry.reason or str(error)
                raise
            return True
        return self._deliver(step)

    # --- pick-up -----------------------------------------------------------------------------
    def _pickup(self, step: NavigationStep) -> bool:
        entry = self._entry(step.target)
        try:
            self._locate(step.target, entry)
            sides = pick_sides(self.config.table, *self.known.seen[step.target])
            self._reach_pick_pose(step, sides)
            for attempt in range(1, self.config.pick_attempts + 1):
                if attempt > 1:  # from where the arm reaches it square-on, if not there yet
                    self._reach_pick_pose(step, sides, PICK_SHIFT)
                entry.pick_attempts = attempt
                detections, self.look = self.look, None
                if detections is None or step.target not in detections.positions:
                    self._status(step, f"detecting (attempt {attempt})")
                    with self._phase("detection"):
                        detections = self.services.detect(
                            self.known.neighbourhood(
                                step.target, self.crossing.side, self.config.pick_view_radius
                            )
                        )
                else:
                    self._status(step, "detected by the survey from here")
                self.known.remember(detections.positions, self.crossing.side)
                if step.target not in detections.positions:
                    entry.reason = f"not seen at its pick-up pose: {detections.message}"
                    continue
                self._status(step, f"picking (attempt {attempt})")
                # what this view misses is still on the table: the arm must not sweep it
                remembered = tuple(i for i in self.known.seen if i not in detections.positions)
                try:
                    with self._phase("pick"):
                        self.services.pick(step.target, detections, remembered)
                except StepError as error:
                    entry.reason = f"pick: {error}"
                    continue
                entry.picked, entry.reason = True, ""
                self.known.picked(step.target)
                return True
        except StepError as error:
            entry.reason = str(error)
        self.services.status(f"{entry.name} cannot be picked: {entry.reason}; next object")
        return False

    def _navigate(
        self, x: float, y: float, yaw: float, label: str, passed: Passed | None = None
    ) -> None:
        """``services.navigate``, remembering the pose reached (None while under way, and
        after a waypoint passed) and the leg's sim time."""
        self.at, self.look = None, None
        start = self.services.sim_time()
        try:
            self.services.navigate(x, y, yaw, label, passed)
        finally:
            leg = {"label": label, "sim": round(self.services.sim_time() - start, 2)}
            self.report.legs.append({**leg, "passed": passed is not None})
        self.at = None if passed else (x, y, yaw)

    def _reach_pick_pose(
        self, step: NavigationStep, sides: list[str], reach: float = REACH_SHIFT
    ) -> None:
        """The pick-up pose in line with the object, else one shifted along the edge; then the
        same at the next side the arm reaches the object from. A robot already on that side
        within ``reach`` of it along the edge (the survey pose, say) stays: a shift of a few
        cm is a turn, a creep and a turn back (5-7 s)."""
        reasons = []
        for side in sides:
            approaches = pick_approaches(
                self.config.table,
                *self.known.seen[step.target],
                self.services.wall_clearance,
                side=side,
            )
            if self.crossing.side == side and self._within_reach(approaches[0], reach):
                return
            self._status(step, f"to the pick-up pose ({side} side)")
            for approach in approaches:
                try:
                    self._go_to_side(side, approach, step.label)
                    return
                except StepError as error:
                    reasons.append(f"{side}: {error}")
                    self._status(step, f"pick-up pose unreachable ({error}); another")
        raise StepError("no pick-up pose reached: " + " | ".join(reasons))

    def _within_reach(self, pose: Approach, reach: float) -> bool:
        """Whether the robot stands where ``pose`` is, or at most ``reach`` from it, facing
        the same way."""
        return self.at is not None and near_pose(self.at, (pose.x, pose.y, pose.yaw), reach)

    def _locate(self, target: int, entry: ObjectReport) -> None:
        """Survey the table's sides, each once, the next chosen by what is known of the table
        (``TableKnowledge.survey_order``) after each look, until ``target``'s tag is seen."""
        tried: set[str] = set()
        while target not in self.known.seen:
            order = self.known.survey_order(target, self.crossing.side)
            side = next((s for s in order if s not in tried), None)
            if side is None:
                raise StepError(f"{entry.name}'s tag was not seen from any side of the table")
            tried.add(side)
            table = self.config.table
            view = pick_approach(table, table.x, table.y, self.services.wall_clearance, side)
            self.services.status(f"{entry.name}: looking for it from the {side} side")
            try:
                self._go_to_side(side, view, f"survey {side}")
            except StepError as error:
                self.services.status(f"survey {side} unreachable ({error}); the next side")
                continue
            with self._phase("detection"):  # Node B sweeps for the objects still unseen
                detections = self.services.detect(self._unseen())
                self.known.remember(detections.positions, side)
                self.look = detections
                self.known.surveyed.add(side)
                if self._unseen():
                    self.known.add_bodies(self._untagged())
                else:
                    self.known.untagged = []

    def _untagged(self) -> list[tuple[float, float, float]]:
        """Where on the table the objects still unseen may stand: the bodies the depth
        camera sees with no tag seen on them (none when it cannot tell: the survey goes on
        round the table)."""
        try:
            bodies = self.services.unexplained(list(self.known.seen.values()))
        except StepError as error:
            self.services.status(f"no look at the table's top ({error}); surveying round it")
            return []
        if bodies:
            where = ", ".join(f"({x:.2f}, {y:.2f}, {h * 100:.0f} cm high)" for x, y, h in bodies)
            self.services.status(f"bodies with no tag seen at {where}")
        return bodies

    def _unseen(self) -> tuple[int, ...]:
        """The objects still to pick whose tags have not been seen yet."""
        return self.known.unseen([o.id for o in self.report.objects if not o.picked])

    def _go_to_side(self, side: str, pose: Approach, label: str) -> None:
        with self._phase("navigation"):
            self.crossing.go_to_side(side, pose, label)

    # --- extra part --------------------------------------------------------------------------
    def _observe(self) -> None:
        """The extra part (``DeliveryTablesObservation``), from leaving the pick-up table to
        the tables' colours told; the circles its scans saw are kept for the delivery poses."""
        self.services.status("extra part: looking for the delivery tables")
        with self._phase("observation"):
            self.crossing.leave(self.config.observation[0][:2], self.at and self.at[:2])
            observation = DeliveryTablesObservation(self.services, self.config, self._navigate)
            try:
                found = observation.run()
            except TablesNotFoundError as error:
                self.report.tables_source = f"extra part failed: {error.last}"
                raise
            self.obstacles = observation.circles
        centres = {colour: (c.x, c.y) for colour, c in found.items()}
        self.tables = delivery_tables(centres, self.config.table_radius)
        self.report.tables, self.report.tables_source = centres, "extra part"
        self.services.status(
            "extra part: "
            + ", ".join(f"{t.colour} at ({t.x:.2f}, {t.y:.2f})" for t in self.tables.values())
        )

    # --- delivery ----------------------------------------------------------------------------
    def _deliver(self, step: NavigationStep) -> bool:
        entry = self._entry(step.target)
        if not self.tables:
            try:
                self._observe()
            except StepError as error:
                entry.reason = str(error)
                self.services.status(f"{entry.name} cannot be delivered: {error}")
                return False
        table = self.tables.get(step.colour)
        if table is None:
            entry.reason = f"no {step.colour} delivery table"
            return False
        others = [t.disc for t in self.tables.values() if t.colour != step.colour]
        others += [
            (c.x, c.y, c.radius)
            for c in self.obstacles
            if all(math.hypot(c.x - t.x, c.y - t.y) > CONE_MERGE for t in self.tables.values())
        ]  # the cones (and anything else round) the observation's scans saw
        poses = delivery_approaches(
            table.centre, self.config.delivery_stand_off, others, self.services.wall_clearance
        )
        blocking = [*others, table.disc, self.crossing.table_disc()]
        poses = self._by_route(step, poses, blocking)[: self.config.delivery_attempts]
        self._status(step, f"to the {step.colour} table")
        reasons = []
        with self._phase("navigation"):
            self.crossing.leave(
                (poses[0].x, poses[0].y) if poses else table.centre, self.at and self.at[:2]
            )
            for pose in poses:
                try:
                    self._navigate(pose.x, pose.y, pose.yaw, step.label)
                    break
                except StepError as error:
                    reasons.append(str(error))
            else:
                entry.reason = "no delivery pose reached: " + " | ".join(reasons)
                self.services.status(f"{entry.name} cannot be delivered: {entry.reason}")
                return False
        self._status(step, "placing")
        try:
            with self._phase("place"):
                self._place(step)
        except StepError as error:
            entry.reason = f"place: {error}"
            self.services.status(f"{entry.name} not delivered: {entry.reason}")
            return False
        entry.delivered, entry.table, entry.reason = True, table.centre, ""
        self.services.status(f"{entry.name} delivered to the {step.colour} table")
        return True

    def _place(self, step: NavigationStep) -> None:
        """Node C's place, once more if Node C went away mid-place: respawned, it still holds
        the object (it resumes what it recorded) and places it from where the arm stopped."""
        try:
            self.services.place(step.target)
        except ServerLostError as error:
            self._status(step, f"{error}; placing again")
            self.services.place(step.target)

    def _by_route(
        self, step: NavigationStep, poses: list[Approach], obstacles: list
    ) -> list[Approach]:
        """The poses clear by DOCK_CLEARANCE first, cheapest route first (from where the robot
        is, plus on to the next object's pick-up pose when that is known), then the others as
        they came (by clearance)."""
        ample = [p for p in poses if p.clearance >= DOCK_CLEARANCE]
        if len(ample) < 2:
            return poses
        points = [(p.x, p.y) for p in ample]
        costs = self.services.route_costs(self.at[:2] if self.at else None, points, obstacles)
        onward = self._next_pick_pose(step)
        if onward is not None:
            back = self.services.route_costs(onward, points, obstacles)
            costs = [a + b for a, b in zip(costs, back, strict=True)]
        order = sorted(range(len(ample)), key=lambda k: costs[k])  # stable: clearance breaks ties
        return [ample[k] for k in order] + [p for p in poses if p.clearance < DOCK_CLEARANCE]

    def _next_pick_pose(self, step: NavigationStep) -> tuple[float, float] | None:
        """Where the next object in the order will be picked from, when its tag was seen."""
        position = self._entry(step.target).position_in_order
        later = (o for o in self.report.objects if o.position_in_order > position)
        following = next((o for o in later if not o.picked), None)
        if following is None or following.id not in self.known.seen:
            return None
        x, y = self.known.seen[following.id]
        table = self.config.table
        side = pick_sides(table, x, y)[0]
        pose = pick_approaches(table, x, y, self.services.wall_clearance, side=side)[0]
        return pose.x, pose.y

    # --- helpers -----------------------------------------------------------------------------
    def _entry(self, tag_id: int) -> ObjectReport:
        return next(o for o in self.report.objects if o.id == tag_id)

    def _status(self, step: NavigationStep, text: str) -> None:
        entry = self._entry(step.target)
        self.services.status(
            f"{entry.position_in_order}/{len(self.report.objects)} {entry.name}: {text}"
        )

    @contextmanager
    def _phase(self, name: str):
        sim, wall = self.services.sim_time(), self.clock()
        try:
            yield
        finally:
            phase = self.report.phases.setdefault(name, {"sim": 0.0, "wall": 0.0})
            phase["sim"] += self.services.sim_time() - sim
            phase["wall"] += self.clock() - wall
