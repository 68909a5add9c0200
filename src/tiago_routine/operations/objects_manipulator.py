"""ObjectsManipulator (the original's): pick up a detected object and place it on a delivery
table, with our planning stack in MoveIt's role.

Pick: home -> safe -> above the target (pre-grasp) -> the target's collision object removed ->
linear approach -> close the gripper -> attach -> linear retreat (lift) -> safe -> home. Grasp
candidates are tried in order; each is planned in full (every motion, with the held object on
the arm for the way back) before anything moves, so a candidate that cannot be finished is
never started. A pick succeeds only when the fingers stall near the object's width, and
still hold it after the lift.

Place: safe_place -> above the table's centre -> linear descent until the object is just above
the top -> open -> detach -> linear retreat -> home.

The robot is reached through an ``ArmInterface`` (operations.arm_interface; the ROS side lives
in adapters.arm_controller), so this sequence is testable against the simulator without a
master. Its settings live in operations.manipulation_settings.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from tiago_routine.errors import Preempted, TiagoRoutineError
from tiago_routine.models.object_catalog import ObjectCatalog, ObjectSpec
from tiago_routine.models.planning_scene import CollisionObject, PlanningScene
from tiago_routine.operations.arm_interface import ArmInterface, ManipulationError
from tiago_routine.operations.arm_model import ArmModel
from tiago_routine.operations.arm_route import Held, Motion, way_back
from tiago_routine.operations.grasps import (
    FingerGeometry,
    Grasp,
    Pose,
    grasp_candidates,
    place_candidates,
)
from tiago_routine.operations.inverse_kinematics import IkError, solve_ik
from tiago_routine.operations.manipulation_scene import (
    DELIVERY_TABLE,
    PICK_TABLE,
    Detection,
    collision_object,
    delivery_scene,
    depth_occupancy,
    find_delivery_tables,
    find_table_column,
    laser_obstacles,
    object_name,
    pick_scene,
    table_slab,
)
from tiago_routine.operations.manipulation_settings import Figures, ManipulationConfig
from tiago_routine.operations.motion_planning import (
    JointPlanner,
    MotionPlanningError,
    cartesian_path,
)
from tiago_routine.operations.trajectory_timing import time_parameterize
from tiago_routine.util.names import MAP_FRAME

DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # tool x along -z
FINGER_LINKS = ("gripper_right_finger_link", "gripper_left_finger_link")  # the pads' bodies
FINGER_SLACK = 0.001  # m: fingers this much wider than a motion's model still count as within
# The planning scene hangs a held object on this link: the fingers are its children, so
# MuJoCo's parent-child rule keeps them from colliding with what they hold.
CARRYING_LINK = "gripper_link"
GRASP_AFTER = 3  # a pick's motions before the grasp: to the safe pose, above, approaching
# s: the shortest finger move commanded; longer ones take their travel at the description's
# finger speed (0.05 m/s: 0.9 s fully open to closed)
GRIPPER_MIN_TIME = 0.3
HOME_TOLERANCE = 0.05  # rad or m: a restarted Node C leaves an arm this near home alone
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
        self.rng = np.random.default_rng(seed)
        self._held: Held | None = None
        self.on_held = on_held
        self._route: list[Motion] = []
        self.on_route = on_route
        self._running: Motion | None = None  # a motion _run left running
        self._opened = config.gripper_open  # the opening a pick's first motion opened to
        self.figures = Figures()
        bare = self._arm_model(PlanningScene(), config.gripper_open)
        self._robot = bare  # the robot alone: what the depth camera sees of itself
        self.fingers = _finger_geometry(bare, config.home)
        self.max_velocity, self.max_acceleration = config.timing_limits(bare)
        self.transit_limits = config.timing_limits(bare, transit=True)
        self.finger_speed = min(bare.velocity_limit(j) for j in config.finger_joints)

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
        return self._route

    @route.setter
    def route(self, route: list[Motion]) -> None:
        self._route = list(route)
        self.on_route(self._route)

    def resume(self, held: Held) -> str:
        """Go on holding ``held`` (recorded by a Node C that was restarted) if the fingers
        still close on it; otherwise release it. Returns what was decided, for the log."""
        fingers = self._gripper(self.config.gripper_closed)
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
        current = self._current()
        offset = float(np.abs(current - c.home).max())
        if offset <= HOME_TOLERANCE:
            self.route = []
            return "the arm is home"
        self._gripper(c.gripper_open)
        moved = f"the arm was {offset:.2f} rad from home"
        steps = way_back(self.route, current, ON_ROUTE_TOLERANCE)
        for step in steps or []:
            if len(step.waypoints) > 1:
                self._run(step, record=False)
        if steps is not None and not self.route:  # the route started at home: back there
            return f"{moved}: backed out the way it came ({len(steps)} motions)"
        scene = PlanningScene()
        column = find_table_column(self.arm.scan_points(), c.column_size, c.scene)
        if column is not None:
            scene.add(table_slab(column, c.table_top, c.table_size, c.scene, self._table_yaw()))
        planner = self._planner(scene, c.gripper_open)
        start = self._current()
        position, rotation = planner.arm.forward(start)
        if position[2] < c.safe_pick[2]:
            up = Pose(np.array([position[0], position[1], c.safe_pick[2]]), rotation)
            try:
                self._run(self._line(planner, start, up, "tucking: up", frozenset()))
            except TiagoRoutineError as error:  # beneath the table top, say: plan from here
                self.feedback(f"tucking: not straight up ({error})")
        self._run(
            self._plan(planner, self._current(), c.home, "tucking: moving home", transit=False)
        )
        return f"{moved}: tucked"

    # --- planning helpers --------------------------------------------------------------------
    def _arm_model(self, scene: PlanningScene, finger: float) -> ArmModel:
        return ArmModel(
            scene.compile(self.robot_xml, self.config.planner.clearance),
            self.config.joints,
            self.config.tool_frame,
            dict.fromkeys(self.config.finger_joints, finger),
        )

    def _planner(self, scene: PlanningScene, finger: float) -> JointPlanner:
        return JointPlanner(
            self._arm_model(scene, finger),
            self.config.planner,
            self.config.limit_margin,
            self.config.vias,
        )

    def _ik(self, planner: JointPlanner, pose: Pose, seeds) -> np.ndarray:
        return solve_ik(
            planner.arm, pose.position, pose.rotation, list(seeds), self.config.ik, self.rng,
            frozenset(), planner.lower, planner.upper,
        )  # fmt: skip

    def _plan(self, planner: JointPlanner, start, goal, status, transit=True) -> Motion:
        result = planner.plan(start, goal)
        self.figures.planning_times.append(result.planning_time)
        return Motion(status, result.waypoints, transit=transit)

    def _line(self, planner: JointPlanner, start, pose: Pose, status, allowed) -> Motion:
        began = time.monotonic()
        line = cartesian_path(
            planner, start, pose.position, pose.rotation, self.config.ik, self.rng, allowed,
            self.max_velocity,
        )  # fmt: skip
        self.figures.planning_times.append(time.monotonic() - began)
        if line.fraction < self.config.planner.cartesian_min_fraction:
            raise MotionPlanningError(
                f"{status}: only {line.fraction:.0%} of the straight line is feasible "
                f"({line.reason})"
            )
        return Motion(status, line.waypoints, dense=True)

    def _safe(self, planner: JointPlanner, position: np.ndarray, seeds) -> np.ndarray:
        return self._ik(planner, Pose(position, DOWN), seeds)

    # --- execution helpers -------------------------------------------------------------------
    def _check_preempt(self) -> None:
        if self.arm.preempted():
            raise Preempted("preempted by the client")

    def _run(self, motion: Motion, record: bool = True, wait: bool = True) -> None:
        """Time and execute ``motion``; with ``record`` it joins the route first (a Node C
        killed during it finds the way back), and an arm home ends the route. Without
        ``wait`` it runs on until ``_finish``."""
        self._check_preempt()
        self.feedback(motion.status)
        velocity, acceleration = (
            self.transit_limits if motion.transit else (self.max_velocity, self.max_acceleration)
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
        self.figures.arm_time += trajectory.duration
        self._running = motion
        try:
            self.arm.execute(self.config.joints, trajectory, wait=False)
        except Preempted:
            raise
        except TiagoRoutineError as error:
            raise ManipulationError(f"{motion.status}: {error}") from error
        if wait:
            self._finish()

    def _finish(self) -> None:
        """Until the motion ``_run`` left running has ended (a preemption stops it)."""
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

    def _table_yaw(self) -> float | None:
        """The pick-up table's yaw in the base frame (the map's less the robot's heading, from
        localization), None without the map."""
        heading = self.arm.heading_in(MAP_FRAME)
        if heading is None:
            return None
        return math.remainder(self.config.table_yaw - heading, math.tau)

    def _current(self) -> np.ndarray:
        return np.asarray(self.arm.joint_positions(self.config.joints), float)

    # --- pick --------------------------------------------------------------------------------
    def pick(self, target_id: int, detections: list[Detection]) -> Held:
        """Pick ``target_id`` among ``detections`` (base_footprint); returns what is held.

        Raises ManipulationError (why), Preempted."""
        self.figures = Figures()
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
        c = self.config
        self.feedback("planning")
        scene = PlanningScene()
        points = self.arm.scan_points()
        column = find_table_column(points, c.column_size, c.scene)
        if column is None:
            self.feedback("the table's column is not in the scan: the slab covers the detections")
        table_yaw = self._table_yaw()
        if column is not None and table_yaw is None:
            self.feedback("no heading in the map: the table's slab is the disc round its column")
        for obj in pick_scene(detections, self.catalog, c.scene, column, c.table_size, table_yaw):
            scene.add(obj)
        for obj in laser_obstacles(points, c.scene, [scene.objects[PICK_TABLE]]):
            scene.add(obj)
        for obj in self._unexplained(scene, detections):
            scene.add(obj)
        start = self._current()
        reasons = []
        first: Motion | None = None  # to the safe pose: it runs while the rest is planned
        try:
            for grasp in grasp_candidates(spec, target.pose, self.fingers, self.config.grasp):
                self._check_preempt()
                try:
                    if first is None:
                        first = self._plan_to_safe(scene, grasp, start)
                        self._open_gripper(grasp)
                        self._run(first, wait=False)
                    motions = self._plan_pick(scene, spec, grasp, first.waypoints[-1], start)
                except (IkError, MotionPlanningError) as error:
                    reasons.append(f"{grasp.name}: {error}")
                    continue
                self.figures.grasp = grasp.name
                return self._execute_pick(spec, grasp, [first, *motions])
        except BaseException:
            self._stop_running()
            raise
        if first is not None:  # back from the safe pose, where no grasp could be planned from
            self._execute_pick(spec, None, [first])
        raise ManipulationError(
            f"no grasp of {spec.name} can be planned: " + " | ".join(reasons[:4])
        )

    def _stop_running(self) -> None:
        """After a failure elsewhere: the motion left running ends (or stops, preempted)
        before the error goes on; its own failure is only reported."""
        try:
            self._finish()
        except TiagoRoutineError as error:
            self.feedback(f"stopping the arm: {error}")

    def _unexplained(
        self, scene: PlanningScene, detections: list[Detection]
    ) -> list[CollisionObject]:
        """What the depth camera sees on the table that no detection explains (a tag Node B
        missed), as boxes; none, with a warning, when there is no depth frame."""
        c = self.config
        settings = c.scene
        try:
            points = self.arm.depth_points(settings.depth_stride, settings.depth_range)
        except TiagoRoutineError as error:
            self.feedback(f"no depth frame ({error}): the scene has the detections and the laser")
            return []
        detected = [scene.objects[object_name(self.catalog[d.id])] for d in detections]
        robot, q = self._robot, self._current()
        robot.set_fixed(
            dict(zip(c.finger_joints, self.arm.joint_positions(c.finger_joints), strict=True))
        )
        boxes = depth_occupancy(
            points,
            scene.objects[PICK_TABLE],
            detected,
            settings,
            own=lambda cloud: robot.own_points(q, cloud, settings.depth_self_padding),
        )
        self.figures.depth_cells = len(boxes)
        if boxes:
            self.feedback(f"{len(boxes)} depth cells on the table that no detection explains")
        return boxes

    def _plan_to_safe(self, scene: PlanningScene, grasp: Grasp, start) -> Motion:
        """The pick's first motion, with the fingers at ``grasp``'s opening."""
        planner = self._planner(scene, self._opening(grasp))
        safe = self._safe(planner, self.config.safe_pick, [start, self.config.home])
        return self._plan(planner, start, safe, "moving to the safe pose")

    def _plan_pick(self, scene: PlanningScene, spec: ObjectSpec, grasp: Grasp, safe, start):
        """The motions after the safe pose ``safe``: above the object, the approach, the
        lift, back to the safe pose and home."""
        c = self.config
        name = object_name(spec)
        opening = self._opening(grasp)
        open_planner = self._planner(scene, opening)
        pre = self._ik(open_planner, grasp.pre_grasp, [safe, start])
        free_scene = PlanningScene(dict(scene.objects))
        free_scene.remove(name)
        free = self._planner(free_scene, opening)
        motions = [
            self._plan(open_planner, safe, pre, f"moving above {spec.name} ({grasp.name})"),
        ]
        approach = self._line(free, pre, grasp.tool, "approaching", frozenset())
        motions.append(approach)
        grasped = approach.waypoints[-1]
        # The way back with the object on the arm (its geometry in gripper_link).
        held_scene = PlanningScene(dict(free_scene.objects))
        finger = max(c.gripper_closed, grasp.width / 2)
        held_model = self._arm_model(PlanningScene(), finger)
        held_scene.attach(
            _in_link(held_model, grasped, grasp.object_in_tool, spec, c.scene.padding),
            CARRYING_LINK,
        )
        held = self._planner(held_scene, finger)
        # Lifting, the object leaves the table it rests on: that contact does not count.
        lift = self._line(held, grasped, grasp.lifted, "lifting", frozenset({PICK_TABLE}))
        lifted = lift.waypoints[-1]
        safe_back = self._safe(held, c.safe_pick, [lifted, safe])
        motions += [
            lift,
            self._plan(held, lifted, safe_back, "moving to the safe pose"),
            self._plan(held, safe_back, c.home, "moving home"),
        ]
        return motions

    def _gripper(
        self, position: float, wait: bool = True, fingers: np.ndarray | None = None
    ) -> np.ndarray | None:
        """Fingers to ``position`` at their speed (a fixed 1-1.5 s a move before), from
        ``fingers`` when the caller has just read them."""
        if fingers is None:
            fingers = self.arm.joint_positions(self.config.finger_joints)
        travel = float(np.max(np.abs(fingers - position)))
        duration = max(GRIPPER_MIN_TIME, travel / self.finger_speed)
        return self.arm.move_gripper(position, duration, wait)

    def _opening(self, grasp: Grasp) -> float:
        """Fingers open just wider than the object (less to hit among its neighbours)."""
        return min(self.config.gripper_open, grasp.width / 2 + self.config.grasp.finger_clearance)

    def _open_gripper(self, grasp: Grasp) -> None:
        """To ``grasp``'s opening: fingers that only open towards it stay inside the model
        the first motion was planned with, so they open on the way (``wait_gripper`` after
        it, ~2 s saved); wider ones close to it first."""
        c = self.config
        self._opened = self._opening(grasp)
        self.feedback("opening the gripper")
        fingers = self.arm.joint_positions(c.finger_joints)
        wait = not np.all(fingers <= self._opened + FINGER_SLACK)
        self._gripper(self._opened, wait, fingers)

    def _execute_pick(self, spec: ObjectSpec, grasp: Grasp | None, motions: list[Motion]):
        """Run the pick's motions (the first already running); a failure backs the arm out
        the way it came (a stalled wrist or a missed grasp must not leave the arm down among
        the objects, in the camera's view, for the next detection), carrying a held object
        back down to where it was grasped and letting go of it there (released where the arm
        stopped, it fell off the table). Without a grasp: only back from the first motion."""
        executed: list[Motion] = []
        try:
            executed.append(motions[0])
            self._finish()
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
        opening = self._opening(grasp)
        if opening != self._opened:  # another grasp's than the one the first motion opened to
            self._gripper(opening)
        for motion in motions[1:GRASP_AFTER]:
            executed.append(motion)
            self._run(motion)
        self._check_preempt()
        self.feedback("grasping")
        fingers = self._gripper(c.gripper_closed)
        expected = grasp.width / 2
        if np.any(np.abs(fingers - expected) > c.width_tolerance):
            self._gripper(c.gripper_open)
            raise ManipulationError(
                f"grasp of {spec.name} failed: fingers at {np.round(fingers, 4).tolist()} m, "
                f"expected about {expected:.4f} (the object is not between them)"
            )
        self.feedback(f"holding {spec.name}: fingers at {np.round(fingers, 4).tolist()} m")
        self.arm.attach(name)
        self.held = Held(spec, grasp.object_in_tool, grasp.name, expected)
        try:
            executed.append(motions[GRASP_AFTER])
            self._run(motions[GRASP_AFTER])  # lifting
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
                self._run(motion)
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
        steps = way_back(executed, self._current(), np.inf)
        try:
            for index, step in zip(reversed(range(len(executed))), steps, strict=True):
                if index < GRASP_AFTER:
                    self.release_held()
                if len(step.waypoints) > 1:
                    self._run(step, record=False)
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
            self._gripper(self.config.gripper_open)

    # --- place -------------------------------------------------------------------------------
    def place(self) -> None:
        """Put the held object upright on the centre of the delivery table ahead (found in the
        laser scan). Raises ManipulationError, Preempted."""
        self.figures = Figures()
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
        start = self._current()
        finger = float(np.mean(self.arm.joint_positions(c.finger_joints)))
        scene = PlanningScene(dict(tables))
        for obj in laser_obstacles(points, c.scene, list(tables.values())):
            scene.add(obj)
        held_model = self._arm_model(PlanningScene(), finger)
        scene.attach(
            _in_link(held_model, start, self.held.object_in_tool, spec, c.scene.padding),
            CARRYING_LINK,
        )
        planner = self._planner(scene, finger)
        try:
            safe = self._safe(planner, c.safe_place, [start, c.home])
            to_safe = self._plan(planner, start, safe, "moving to the safe place pose")
        except (IkError, MotionPlanningError) as error:
            raise ManipulationError(f"cannot reach the safe place pose: {error}") from error
        self._run(to_safe, wait=False)  # while the rest is planned
        try:
            self._place_from(to_safe, safe, start, planner, tables, circle, table)
        except BaseException:
            self._stop_running()
            raise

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
            self._check_preempt()
            try:
                above_q = self._ik(planner, above, [safe, start])
                to_above = self._plan(planner, safe, above_q, "moving above the delivery table")
                # Touching down is the point of the descent.
                lower = self._line(planner, above_q, release, "lowering", frozenset({table.name}))
                placed = PlanningScene(dict(tables))
                placed.add(collision_object(spec, release.compose(self.held.object_in_tool), 0.0))
                open_planner = self._planner(placed, c.gripper_open)
                back = release.moved(-c.grasp.approach_distance * release.rotation[:, 0])
                retreat = self._line(
                    open_planner, lower.waypoints[-1], back, "retreating", frozenset({name})
                )
                home = self._plan(open_planner, retreat.waypoints[-1], c.home, "moving home")
            except (IkError, MotionPlanningError) as error:
                reasons.append(str(error))
                continue
            self._finish()
            for motion in (to_above, lower):
                self._run(motion)
            self.feedback("releasing")
            self._gripper(c.gripper_open)
            self.arm.detach(name)
            self.held = None
            self._run(retreat)
            # Closing on the way home keeps the fingers inside the open model; the next pick
            # then opens them on its way to the safe pose.
            self._gripper(c.gripper_closed, wait=False)
            self._run(home)
            self.arm.wait_gripper()
            self.feedback(f"placed {spec.name}")
            return
        self._finish()
        self._run(to_safe.reversed())  # home again, holding it
        raise ManipulationError(
            f"no place pose for {spec.name} on the table at ({circle.x:.2f}, {circle.y:.2f}) "
            "can be planned: " + " | ".join(reasons[:3])
        )


def _in_link(
    model: ArmModel, q: np.ndarray, object_in_tool: Pose, spec: ObjectSpec, padding: float
) -> CollisionObject:
    """The held object's collision object in the carrying link's frame, the arm at ``q``."""
    link = Pose(*model.frame(q, CARRYING_LINK))
    held = Pose(*model.forward(q)).compose(object_in_tool)
    return collision_object(spec, link.inverse().compose(held), padding)


def _finger_geometry(arm: ArmModel, q: np.ndarray) -> FingerGeometry:
    """The pads' reach along the tool's x axis, measured on the model."""
    position, rotation = arm.forward(q)
    reach = []
    model, data = arm.model, arm.data
    for body in FINGER_LINKS:
        for geom in range(model.ngeom):
            if model.geom_bodyid[geom] != model.body(body).id:
                continue
            half = model.geom_size[geom]
            corners = np.array(np.meshgrid(*[[-h, h] for h in half])).T.reshape(-1, 3)
            world = data.geom_xpos[geom] + corners @ data.geom_xmat[geom].reshape(3, 3).T
            reach.extend((world - position) @ rotation[:, 0])
    reach = np.array(reach)
    return FingerGeometry(tip=float(reach.max()), middle=float((reach.max() + reach.min()) / 2))
