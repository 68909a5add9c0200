"""ObjectsManipulator (the original's): pick up a detected object and place it on a delivery
table, with our planning stack in MoveIt's role.

Pick: home -> safe -> above the target (pre-grasp) -> the target's collision object removed ->
linear approach -> close the gripper -> attach -> linear retreat (lift) -> safe -> home, the
safe pose a stop only where the way by it is the quicker (ManipulationPlanner.plan_by). Grasp
candidates are tried in order; each is planned in full (every motion, with the held object on
the arm for the way back) before anything moves, so a candidate that cannot be finished is
never started. A pick succeeds only when the fingers stall near the object's width, and
still hold it after the lift.

Place: safe_place -> above the table's centre -> linear descent until the object is just above
the top -> open -> detach -> linear retreat -> home -> a look at the place point: the object
must stand there upright (operations.place_check), else the place failed.

The motions are planned by a ``ManipulationPlanner`` (operations.manipulation_planner) and run
by a ``MotionRunner`` (operations.motion_runner, which keeps the route from home), on the
scene ``SensedScene`` builds from the sensors (operations.sensed_scene); the robot is
reached through an ``ArmInterface`` (operations.arm_interface; the ROS side lives in
adapters.arm_controller), so this sequence is testable against the simulator without a
master. Its settings live in operations.manipulation_settings.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from tiago_routine.errors import TiagoRoutineError
from tiago_routine.models.object_catalog import ObjectCatalog, ObjectSpec
from tiago_routine.models.planning_scene import PlanningScene
from tiago_routine.operations.arm_interface import ArmInterface, ManipulationError
from tiago_routine.operations.arm_route import Held, Motion, way_back
from tiago_routine.operations.grasps import (
    Grasp,
    Pose,
    grasp_candidates,
    place_candidates,
)
from tiago_routine.operations.inverse_kinematics import IkError
from tiago_routine.operations.manipulation_planner import CARRYING_LINK, ManipulationPlanner
from tiago_routine.operations.manipulation_scene import (
    DELIVERY_TABLE,
    Detection,
    delivery_scene,
    find_delivery_tables,
    laser_obstacles,
    object_name,
)
from tiago_routine.operations.manipulation_settings import Figures, ManipulationConfig
from tiago_routine.operations.motion_planning import (
    MotionPlanningError,
)
from tiago_routine.operations.motion_runner import HOME_TOLERANCE, MotionRunner
from tiago_routine.operations.place_check import place_failure
from tiago_routine.operations.sensed_scene import SensedScene

FINGER_SLACK = 0.001  # m: fingers this much wider than a motion's model still count as within
GRASP_AFTER = 3  # a pick's motions before the grasp: to the safe pose, above, approaching
ON_ROUTE_TOLERANCE = 0.05  # rad or m: an arm this near a recorded motion's path is on it


class ObjectsManipulator:
    def __init__(
        self,
        robot_xml: str,
        catalog: ObjectCatalog,
        config: ManipulationConfig,
        arm: ArmInterface,
        feedback: Callable[[str], None] = lambda status: None,
        seed: int = 0,
        on_held: Callable[[Held | None], None] = lambda held: None,
        on_route: Callable[[list[Motion]], None] = lambda route: None,
    ) -> None:
        self.robot_xml = robot_xml
        self.catalog = catalog
        self.config = config
        self.arm = arm
        self.feedback = feedback
        self._held: Held | None = None
        self.on_held = on_held
        self._opened = config.gripper_open  # the opening a pick's first motion opened to
        self.planner = ManipulationPlanner(robot_xml, config, seed)
        self.figures = Figures()
        self.runner = MotionRunner(arm, config, self.planner, feedback, self._timed, on_route)
        self.sensed = SensedScene(
            arm, catalog, config, self.planner.robot, self.runner.current, feedback
        )

    @property
    def held(self) -> Held | None:
        return self._held

    @held.setter
    def held(self, held: Held | None) -> None:
        self._held = held
        self.on_held(held)

    @property
    def route(self) -> list[Motion]:
        """The motions run since the arm last left home: the way back for a restarted Node C."""
        return self.runner.route

    @route.setter
    def route(self, route: list[Motion]) -> None:
        self.runner.route = route

    def resume(self, held: Held) -> str:
        """Go on holding ``held`` (recorded by a Node C that was restarted) if the fingers
        still close on it; otherwise release it. Returns what was decided, for the log."""
        fingers = self.runner.gripper(self.config.gripper_closed)
        if np.all(np.abs(fingers - held.finger) <= self.config.width_tolerance):
            self.held = held
            return f"still holding {held.spec.name}: fingers at {np.round(fingers, 4).tolist()} m"
        self._held = held  # for release_held: detach it, open the gripper, forget it
        self.release_held()
        return (
            f"{held.spec.name} was recorded as held but the fingers close to "
            f"{np.round(fingers, 4).tolist()} m (expected {held.finger:.4f}): released"
        )

    def tuck(self) -> str:
        """Home from wherever a restarted Node C finds the arm with nothing held (a pick or a
        place cut short; a detection would see the arm). The gripper opens; on the route the
        arm came by (``route``, recorded by the previous run) it backs out along it, which
        touched nothing on the way in, to where the route started. Off it (no record, or the
        arm was moved since), the tool goes straight up to the safe height (clear of the low
        objects, not known yet) and then a plan home against the pick-up table the laser sees.
        Returns what was done, for the log."""
        c = self.config
        current = self.runner.current()
        offset = float(np.abs(current - c.home).max())
        if offset <= HOME_TOLERANCE:
            self.route = []
            return "the arm is home"
        self.runner.gripper(c.gripper_open)
        moved = f"the arm was {offset:.2f} rad from home"
        steps = way_back(self.route, current, ON_ROUTE_TOLERANCE)
        for step in steps or []:
            if len(step.waypoints) > 1:
                self.runner.run(step, record=False)
        if steps is not None and not self.route:  # the route started at home: back there
            return f"{moved}: backed out the way it came ({len(steps)} motions)"
        planner = self.planner.planner(self.sensed.table_only(), c.gripper_open)
        start = self.runner.current()
        position, rotation = planner.arm.forward(start)
        if position[2] < c.safe_pick[2]:
            up = Pose(np.array([position[0], position[1], c.safe_pick[2]]), rotation)
            try:
                self.runner.run(self.planner.line(planner, start, up, "tucking: up", frozenset()))
            except TiagoRoutineError as error:  # beneath the table top, say: plan from here
                self.feedback(f"tucking: not straight up ({error})")
        self.runner.run(
            self.planner.plan(
                planner, self.runner.current(), c.home, "tucking: moving home", transit=False
            )
        )
        return f"{moved}: tucked"

    def _timed(self, seconds: float) -> None:
        self.figures.arm_time += seconds

    def _new_figures(self) -> None:
        """A pick's or a place's figures, the planner's times among them."""
        self.planner.planning_times = []
        self.figures = Figures(planning_times=self.planner.planning_times)

    # --- pick --------------------------------------------------------------------------------
    def pick(self, target_id: int, detections: list[Detection]) -> Held:
        """Pick ``target_id`` among ``detections`` (base_footprint); returns what is held.

        Raises ManipulationError (why), Preempted."""
        self._new_figures()
        if self.held is not None:
            raise ManipulationError(f"already holding {self.held.spec.name}; place it first")
        by_id = {d.id: d for d in detections}
        if target_id not in by_id:
            raise ManipulationError(
                f"target id {target_id} is not among the detected objects {sorted(by_id)}"
            )
        if target_id not in self.catalog.pickable_ids:
            raise ManipulationError(f"id {target_id} is not a pickable object")
        spec = self.catalog[target_id]
        target = by_id[target_id]
        self.feedback("planning")
        scene, self.figures.depth_cells = self.sensed.for_pick(detections, target.pose.position)
        start = self.runner.current()
        reasons = []
        first: Motion | None = None  # to the safe pose: it runs while the rest is planned
        try:
            fingers = self.planner.fingers
            for grasp in grasp_candidates(spec, target.pose, fingers, self.config.grasp):
                self.runner.check_preempt()
                try:
                    if first is None:
                        first, safe = self.planner.to_safe_pick(scene, grasp, start)
                        self._open_gripper(grasp)
                        self.runner.run(first, wait=False)
                    motions = self.planner.pick_motions(
                        scene, spec, grasp, first.waypoints[-1], safe, start
                    )
                except (IkError, MotionPlanningError) as error:
                    reasons.append(f"{grasp.name}: {error}")
                    continue
                self.figures.grasp = grasp.name
                return self._execute_pick(spec, grasp, [first, *motions])
        except BaseException:
            self.runner.stop_running()
            raise
        if first is not None:  # back from the safe pose, where no grasp could be planned from
            self._execute_pick(spec, None, [first])
        raise ManipulationError(
            f"no grasp of {spec.name} can be planned: " + " | ".join(reasons[:4])
        )

    def _open_gripper(self, grasp: Grasp) -> None:
        """To ``grasp``'s opening: fingers that only open towards it stay inside the model
        the first motion was planned with, so they open on the way (``wait_gripper`` after
        it, ~2 s saved); wider ones close to it first."""
        c = self.config
        self._opened = self.planner.opening(grasp)
        self.feedback("opening the gripper")
        fingers = self.arm.joint_positions(c.finger_joints)
        wait = not np.all(fingers <= self._opened + FINGER_SLACK)
        self.runner.gripper(self._opened, wait, fingers)

    def _execute_pick(self, spec: ObjectSpec, grasp: Grasp | None, motions: list[Motion]):
        """Run the pick's motions (the first already running); a failure backs the arm out
        the way it came (a stalled wrist or a missed grasp must not leave the arm down among
        the objects, in the camera's view, for the next detection), carrying a held object
        back down to where it was grasped and letting go of it there (released where the arm
        stopped, it fell off the table). Without a grasp: only back from the first motion."""
        executed: list[Motion] = []
        try:
            executed.append(motions[0])
            self.runner.finish()
            self.arm.wait_gripper()
            if grasp is not None:
                return self._pick_motions(spec, grasp, motions, executed)
        except ManipulationError:
            try:
                self._retreat(executed)
            finally:
                self.release_held()
            raise
        self._retreat(executed)
        return None

    def _pick_motions(self, spec, grasp: Grasp, motions: list[Motion], executed: list) -> Held:
        c = self.config
        name = object_name(spec)
        opening = self.planner.opening(grasp)
        if opening != self._opened:  # another grasp's than the one the first motion opened to
            self.runner.gripper(opening)
        for motion in motions[1:GRASP_AFTER]:
            executed.append(motion)
            self.runner.run(motion)
        self.runner.check_preempt()
        self.feedback("grasping")
        fingers = self.runner.gripper(c.gripper_closed)
        expected = grasp.width / 2
        if np.any(np.abs(fingers - expected) > c.width_tolerance):
            self.runner.gripper(c.gripper_open)
            raise ManipulationError(
                f"grasp of {spec.name} failed: fingers at {np.round(fingers, 4).tolist()} m, "
                f"expected about {expected:.4f} (the object is not between them)"
            )
        self.feedback(f"holding {spec.name}: fingers at {np.round(fingers, 4).tolist()} m")
        self.arm.attach(name)
        self.held = Held(spec, grasp.object_in_tool, grasp.name, expected)
        try:
            executed.append(motions[GRASP_AFTER])
            self.runner.run(motions[GRASP_AFTER])  # lifting
            # Still commanded closed: with nothing between them the fingers have closed (closing
            # them again, 1.7 s, eased the squeeze: only then did an unwelded object slip).
            fingers = self.arm.joint_positions(c.finger_joints)
            if np.any(np.abs(fingers - expected) > c.width_tolerance):
                self.release_held()  # nothing to carry back: the fingers open before going down
                raise ManipulationError(
                    f"{spec.name} slipped out while lifting: fingers at "
                    f"{np.round(fingers, 4).tolist()} m"
                )
            for motion in motions[4:]:
                executed.append(motion)
                self.runner.run(motion)
        except ManipulationError:
            raise  # still held: _execute_pick carries it back
        except BaseException:
            self.release_held()
            raise
        self.feedback(f"picked {spec.name}")
        return self.held

    def _retreat(self, executed: list[Motion]) -> None:
        """Back along the motions already run (the last one only from where the arm is), each
        reversed and timed as it was (a Cartesian line through its points, not stopping at
        each), to where the pick started; what is held is let go of where it was grasped,
        before backing through the motions that led there. A failure here is reported, not
        raised."""
        if not executed:
            return
        steps = way_back(executed, self.runner.current(), np.inf)
        try:
            for index, step in zip(reversed(range(len(executed))), steps, strict=True):
                if index < GRASP_AFTER:
                    self.release_held()
                if len(step.waypoints) > 1:
                    self.runner.run(step, record=False)
        except TiagoRoutineError as error:
            self.feedback(f"could not back out: {error}")

    def release_held(self) -> None:
        """Nothing stays attached after a failure (the original left objects stuck)."""
        if self.held is None:
            return
        name = object_name(self.held.spec)
        self.held = None
        try:
            self.arm.detach(name)
        finally:
            self.runner.gripper(self.config.gripper_open)

    # --- place -------------------------------------------------------------------------------
    def place(self) -> None:
        """Put the held object upright on the centre of the delivery table ahead (found in the
        laser scan). Raises ManipulationError, Preempted."""
        self._new_figures()
        if self.held is None:
            raise ManipulationError("nothing is held: pick an object first")
        c = self.config
        spec = self.held.spec
        self.feedback("planning")
        # The table straight ahead is the one to place on; its neighbours are obstacles.
        points = self.arm.scan_points()
        circles = find_delivery_tables(points, c.delivery_radius, c.scene)
        names = [DELIVERY_TABLE] + [f"{DELIVERY_TABLE}_{k}" for k in range(1, len(circles))]
        tables = {
            name: delivery_scene(
                seen, c.delivery_radius, c.delivery_height, c.scene.delivery_padding, name
            )
            for name, seen in zip(names, circles, strict=True)
        }
        circle, table = circles[0], tables[DELIVERY_TABLE]
        start = self.runner.current()
        finger = float(np.mean(self.arm.joint_positions(c.finger_joints)))
        scene = PlanningScene(dict(tables))
        for obj in laser_obstacles(points, c.scene, list(tables.values())):
            scene.add(obj)
        scene.attach(
            self.planner.held_object(start, self.held.object_in_tool, spec, finger),
            CARRYING_LINK,
        )
        planner = self.planner.planner(scene, finger)
        try:
            safe = self.planner.safe(planner, c.safe_place, [start, c.home])
            to_safe = self.planner.plan(planner, start, safe, "moving to the safe place pose")
        except (IkError, MotionPlanningError) as error:
            raise ManipulationError(f"cannot reach the safe place pose: {error}") from error
        self.runner.run(to_safe, wait=False)  # while the rest is planned
        try:
            self._place_from(to_safe, safe, start, planner, tables, circle, table)
        except BaseException:
            self.runner.stop_running()
            raise

    def _check_placed(self, spec: ObjectSpec, circle) -> None:
        """Raises ManipulationError when the released object does not stand upright on the
        table (operations.place_check); a place the head cannot look at is taken as done,
        with a warning."""
        c = self.config
        top = c.delivery_height
        try:
            self.arm.look_at(np.array([circle.x, circle.y, top + spec.height / 2]))
            points = self.arm.depth_frame(c.scene.depth_stride).points()
        except TiagoRoutineError as error:
            self.feedback(f"cannot look at the placed {spec.name} ({error}): taken as placed")
            return
        why = place_failure(points, (circle.x, circle.y), top, spec, c.place_check)
        if why is not None:
            raise ManipulationError(f"released {spec.name} on the table, but {why}")

    def _place_from(self, to_safe: Motion, safe, start, planner, tables, circle, table) -> None:
        c = self.config
        spec = self.held.spec
        name = object_name(spec)
        reasons = []
        candidates = place_candidates(
            spec, self.held.object_in_tool, np.array([circle.x, circle.y]),
            c.delivery_height, c.grasp,
        )  # fmt: skip
        for above, release in candidates:
            self.runner.check_preempt()
            try:
                to_above, lower, retreat, home = self.planner.place_motions(
                    planner, tables, table, spec, self.held.object_in_tool, safe, start,
                    above, release,
                )  # fmt: skip
            except (IkError, MotionPlanningError) as error:
                reasons.append(str(error))
                continue
            self.runner.finish()
            for motion in (to_above, lower):
                self.runner.run(motion)
            self.feedback("releasing")
            self.runner.gripper(c.gripper_open)
            self.arm.detach(name)
            self.held = None
            self.runner.run(retreat)
            # Closing on the way home keeps the fingers inside the open model; the next pick
            # then opens them on its way to the safe pose.
            self.runner.gripper(c.gripper_closed, wait=False)
            self.runner.run(home)
            self.arm.wait_gripper()
            self._check_placed(spec, circle)
            self.feedback(f"placed {spec.name}")
            return
        self.runner.finish()
        self.runner.run(to_safe.reversed())  # home again, holding it
        raise ManipulationError(
            f"no place pose for {spec.name} on the table at ({circle.x:.2f}, {circle.y:.2f}) "
            "can be planned: " + " | ".join(reasons[:3])
        )
