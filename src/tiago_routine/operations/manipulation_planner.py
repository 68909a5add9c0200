"""ManipulationPlanner: the motions of a pick and of a place, planned before anything moves
(MoveIt's move_group role): arm models of a planning scene, IK, OMPL plans, Cartesian lines,
the safe poses, the fingers' geometry. Pure planning on the MuJoCo model: no robot, no ROS.
"""

from __future__ import annotations

import contextlib
import time

import numpy as np

from tiago_routine.models.object_catalog import ObjectSpec
from tiago_routine.models.planning_scene import CollisionObject, PlanningScene
from tiago_routine.operations.arm_model import ArmModel
from tiago_routine.operations.arm_route import Motion
from tiago_routine.operations.grasps import FingerGeometry, Grasp, Pose
from tiago_routine.operations.inverse_kinematics import solve_ik
from tiago_routine.operations.manipulation_scene import PICK_TABLE, collision_object, object_name
from tiago_routine.operations.manipulation_settings import ManipulationConfig
from tiago_routine.operations.motion_planning import (
    JointPlanner,
    MotionPlanningError,
    cartesian_path,
)
from tiago_routine.operations.trajectory_timing import time_parameterize

DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # tool x along -z
FINGER_LINKS = ("gripper_right_finger_link", "gripper_left_finger_link")  # the pads' bodies
# The planning scene hangs a held object on this link: the fingers are its children, so
# MuJoCo's parent-child rule keeps them from colliding with what they hold.
CARRYING_LINK = "gripper_link"


class ManipulationPlanner:
    """Plans on ``robot_xml`` (the MJCF the simulator runs) with ``config``'s settings.

    ``planning_times`` collects each plan's and line's planning time (wall s) since it was
    last emptied; ``robot`` is the arm alone (what the depth camera sees of itself)."""

    def __init__(self, robot_xml: str, config: ManipulationConfig, seed: int = 0) -> None:
        self.robot_xml = robot_xml
        self.config = config
        self.rng = np.random.default_rng(seed)
        self.planning_times: list[float] = []
        self.robot = self.arm_model(PlanningScene(), config.gripper_open)
        self.fingers = finger_geometry(self.robot, config.home)
        self.max_velocity, self.max_acceleration = config.timing_limits(self.robot)
        self.transit_limits = config.timing_limits(self.robot, transit=True)
        self.finger_speed = min(self.robot.velocity_limit(j) for j in config.finger_joints)

    # --- the pieces --------------------------------------------------------------------------
    def arm_model(self, scene: PlanningScene, finger: float) -> ArmModel:
        """The arm in ``scene`` with the fingers held at ``finger``."""
        return ArmModel(
            scene.compile(self.robot_xml, self.config.planner.clearance),
            self.config.joints,
            self.config.tool_frame,
            dict.fromkeys(self.config.finger_joints, finger),
        )

    def planner(self, scene: PlanningScene, finger: float) -> JointPlanner:
        return JointPlanner(
            self.arm_model(scene, finger),
            self.config.planner,
            self.config.limit_margin,
            self.config.vias,
        )

    def ik(self, planner: JointPlanner, pose: Pose, seeds) -> np.ndarray:
        return solve_ik(
            planner.arm, pose.position, pose.rotation, list(seeds), self.config.ik, self.rng,
            frozenset(), planner.lower, planner.upper,
        )  # fmt: skip

    def plan(self, planner: JointPlanner, start, goal, status: str, transit=True) -> Motion:
        """A collision-free joint path from ``start`` to ``goal`` (OMPL, or a named via)."""
        result = planner.plan(start, goal)
        self.planning_times.append(result.planning_time)
        return Motion(status, result.waypoints, transit=transit)

    def plan_by(self, planner: JointPlanner, start, stop, goal, status: str) -> Motion:
        """``start`` to ``goal`` the quicker way at the transit limits: on the straight line
        or through a named via, or stopping at ``stop`` (the original's safe pose) on the way.
        Each stop is a rest (the planned moves stop at every waypoint), so the original's
        stop stays only where it pays; the legs by ``stop`` search with OMPL only when no
        straight line or via reaches ``goal``."""
        began = time.monotonic()
        ways = []
        with contextlib.suppress(MotionPlanningError):
            ways.append(planner.plan(start, goal, search=False).waypoints)
        search = not ways
        try:
            first = planner.plan(start, stop, search=search).waypoints
            ways.append(np.vstack([first, planner.plan(stop, goal, search=search).waypoints[1:]]))
        except MotionPlanningError:
            if search:
                raise
        finally:
            self.planning_times.append(time.monotonic() - began)
        return Motion(status, min(ways, key=self.transit_duration), transit=True)

    def transit_duration(self, waypoints: np.ndarray) -> float:
        """s: a planned move through ``waypoints`` at the transit limits."""
        velocity, acceleration = self.transit_limits
        return time_parameterize(waypoints, velocity, acceleration).duration

    def line(self, planner: JointPlanner, start, pose: Pose, status: str, allowed) -> Motion:
        """The tool on a straight line from ``start`` to ``pose``; ``allowed``: the collision
        objects it may touch. Raises MotionPlanningError when too little of it is feasible."""
        began = time.monotonic()
        line = cartesian_path(
            planner, start, pose.position, pose.rotation, self.config.ik, self.rng, allowed,
            self.max_velocity,
        )  # fmt: skip
        self.planning_times.append(time.monotonic() - began)
        if line.fraction < self.config.planner.cartesian_min_fraction:
            raise MotionPlanningError(
                f"{status}: only {line.fraction:.0%} of the straight line is feasible "
                f"({line.reason})"
            )
        return Motion(status, line.waypoints, dense=True)

    def safe(self, planner: JointPlanner, position: np.ndarray, seeds) -> np.ndarray:
        """The joints that put the tool at ``position`` pointing down."""
        return self.ik(planner, Pose(position, DOWN), seeds)

    def opening(self, grasp: Grasp) -> float:
        """Fingers open just wider than the object (less to hit among its neighbours)."""
        return min(self.config.gripper_open, grasp.width / 2 + self.config.grasp.finger_clearance)

    def held_object(
        self, q: np.ndarray, object_in_tool: Pose, spec: ObjectSpec, finger: float
    ) -> CollisionObject:
        """The held object's collision object in the carrying link's frame, the arm at ``q``
        with the fingers at ``finger``."""
        model = self.arm_model(PlanningScene(), finger)
        link = Pose(*model.frame(q, CARRYING_LINK))
        held = Pose(*model.forward(q)).compose(object_in_tool)
        return collision_object(spec, link.inverse().compose(held), self.config.scene.padding)

    # --- a pick ------------------------------------------------------------------------------
    def to_safe_pick(self, scene: PlanningScene, grasp: Grasp, start) -> tuple[Motion, np.ndarray]:
        """A pick's first motion, with the fingers at ``grasp``'s opening, and the safe pose:
        the motion goes to the safe pose, or only to the named via it passes on the way there
        (the rest is planned from that stop while the arm moves, and through the safe pose
        only where the way on needs it)."""
        planner = self.planner(scene, self.opening(grasp))
        safe = self.safe(planner, self.config.safe_pick, [start, self.config.home])
        motion = self.plan(planner, start, safe, "moving to the safe pose")
        stop = motion.waypoints[-2]
        if len(motion.waypoints) > 2 and any(np.array_equal(stop, v) for v in planner.vias):
            motion = Motion("moving over the table", motion.waypoints[:-1], transit=True)
        return motion, safe

    def pick_motions(
        self, scene: PlanningScene, spec: ObjectSpec, grasp: Grasp, stop, safe, start
    ) -> list[Motion]:
        """The motions after the first one's ``stop`` (``safe``: the safe pose): above the
        object, the approach, the lift, home (by the safe pose where needed)."""
        c = self.config
        opening = self.opening(grasp)
        open_planner = self.planner(scene, opening)
        pre = self.ik(open_planner, grasp.pre_grasp, [safe, start])
        free_scene = PlanningScene(dict(scene.objects))
        free_scene.remove(object_name(spec))
        free = self.planner(free_scene, opening)
        above = f"moving above {spec.name} ({grasp.name})"
        motions = [self.plan_by(open_planner, stop, safe, pre, above)]
        approach = self.line(free, pre, grasp.tool, "approaching", frozenset())
        motions.append(approach)
        grasped = approach.waypoints[-1]
        # The way back with the object on the arm (its geometry in gripper_link).
        held_scene = PlanningScene(dict(free_scene.objects))
        finger = max(c.gripper_closed, grasp.width / 2)
        held_scene.attach(
            self.held_object(grasped, grasp.object_in_tool, spec, finger), CARRYING_LINK
        )
        held = self.planner(held_scene, finger)
        # Lifting, the object leaves the table it rests on: that contact does not count.
        lift = self.line(held, grasped, grasp.lifted, "lifting", frozenset({PICK_TABLE}))
        lifted = lift.waypoints[-1]
        safe_back = self.safe(held, c.safe_pick, [lifted, safe])
        return [*motions, lift, self.plan_by(held, lifted, safe_back, c.home, "moving home")]

    # --- a place -----------------------------------------------------------------------------
    def place_motions(
        self,
        planner: JointPlanner,
        tables: dict[str, CollisionObject],
        table: CollisionObject,
        spec: ObjectSpec,
        object_in_tool: Pose,
        safe,
        start,
        above: Pose,
        release: Pose,
    ) -> list[Motion]:
        """From the safe place pose ``safe``: above the table, lowering to ``release``,
        retreating with the fingers open and home."""
        c = self.config
        above_q = self.ik(planner, above, [safe, start])
        to_above = self.plan(planner, safe, above_q, "moving above the delivery table")
        # Touching down is the point of the descent.
        lower = self.line(planner, above_q, release, "lowering", frozenset({table.name}))
        # Released, the object drops to the table and settles where it lands: it is padded as
        # every object of the scene is, so the way home keeps that much more from it.
        placed = PlanningScene(dict(tables))
        placed.add(collision_object(spec, release.compose(object_in_tool), c.scene.padding))
        open_planner = self.planner(placed, c.gripper_open)
        back = release.moved(-c.grasp.approach_distance * release.rotation[:, 0])
        retreat = self.line(
            open_planner, lower.waypoints[-1], back, "retreating", frozenset({object_name(spec)})
        )
        home = self.plan(open_planner, retreat.waypoints[-1], c.home, "moving home")
        return [to_above, lower, retreat, home]


def finger_geometry(arm: ArmModel, q: np.ndarray) -> FingerGeometry:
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
