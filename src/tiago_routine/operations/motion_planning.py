"""Motion planning for the group (MoveIt's planning pipeline): collision-free joint-space
paths with OMPL (RRTConnect by default, path simplification) and straight tool lines by IK
at small steps (MoveIt's computeCartesianPath), both against an ArmModel's planning scene.
No ROS."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from scipy.spatial.transform import Rotation, Slerp

from tiago_routine.errors import TiagoRoutineError
from tiago_routine.operations.arm_model import ArmModel
from tiago_routine.operations.inverse_kinematics import IkError, IkSettings, refine, solve_ik
from tiago_routine.util.settings import from_section

ou.setLogLevel(ou.LogLevel.LOG_WARN)
JIGGLE_ATTEMPTS = 100  # tries to move an invalid start out of collision
JIGGLE_MAX = 0.05  # rad: the largest jiggle (the controllers' goal tolerance is 0.02)


class MotionPlanningError(TiagoRoutineError):
    """No path: the start or goal is invalid, or the planner ran out of time."""


@dataclass(frozen=True)
class PlannerSettings:
    planner: str = "RRTConnect"
    timeout: float = 3.0
    attempts: int = 2
    resolution: float = 0.02
    clearance: float = 0.0
    cartesian_step: float = 0.005
    cartesian_max_jump: float = 0.2
    cartesian_min_fraction: float = 0.95

    @classmethod
    def from_config(cls, config: dict) -> PlannerSettings:
        return from_section(cls, config)


@dataclass(frozen=True)
class PlanResult:
    waypoints: np.ndarray  # (N, J), start first
    planning_time: float  # wall s


@dataclass(frozen=True)
class CartesianResult:
    waypoints: np.ndarray
    fraction: float  # of the line achieved (1.0: all of it)
    reason: str  # why it stopped short ("" when it did not)


class JointPlanner:
    """OMPL in the group's joint space, kept ``limit_margin`` inside the joints' limits.

    ``vias`` (joint vectors, the config's named poses) are tried before OMPL when the straight
    line is blocked: start -> via -> goal when both legs are free. The tucked home's line to
    a tool-down pose above the table goes through the table at every pick pose; RRTConnect's
    way round took 0.5-2.3 s to plan and its 4-7 waypoints, each a stop, 5-13 s to drive."""

    def __init__(
        self,
        arm: ArmModel,
        settings: PlannerSettings,
        limit_margin: float = 0.0,
        vias: Sequence[np.ndarray] = (),
    ):
        self.arm = arm
        self.settings = settings
        self.lower = arm.lower + limit_margin
        self.upper = arm.upper - limit_margin
        self.vias = [np.asarray(v, float) for v in vias]
        self.allowed: frozenset[str] = frozenset()

    def valid(self, q: np.ndarray) -> bool:
        q = np.asarray(q, float)
        if np.any(q < self.lower - 1e-9) or np.any(q > self.upper + 1e-9):
            return False
        return not self.arm.collisions(q, self.allowed)

    def explain(self, q: np.ndarray) -> str:
        """Why ``q`` is invalid, for error messages."""
        q = np.asarray(q, float)
        outside = [
            f"{name} {value:.3f} outside [{low:.3f}, {high:.3f}]"
            for name, value, low, high in zip(
                self.arm.joints, q, self.lower, self.upper, strict=True
            )
            if value < low - 1e-9 or value > high + 1e-9
        ]
        hits = [str(c) for c in self.arm.collisions(q, self.allowed)]
        return "; ".join(outside + hits[:3]) or "valid"

    def motion_valid(self, start: np.ndarray, end: np.ndarray) -> bool:
        """Every state along the segment at the checking resolution is valid."""
        steps = max(1, int(np.ceil(np.max(np.abs(end - start)) / self.settings.resolution)))
        return all(self.valid(start + (end - start) * i / steps) for i in range(1, steps + 1))

    def plan(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        allowed: frozenset[str] = frozenset(),
        search: bool = True,
    ) -> PlanResult:
        """A collision-free path from ``start`` to ``goal`` (joint vectors).

        ``allowed`` names objects whose contacts do not count (the one being grasped); without
        ``search`` only the straight line and the vias are tried, not OMPL.
        Raises MotionPlanningError with the reason."""
        self.allowed = frozenset(allowed)
        began = time.monotonic()
        start = np.clip(np.asarray(start, float), self.lower, self.upper)
        goal = np.asarray(goal, float)
        if not self.valid(goal):
            raise MotionPlanningError(f"the goal configuration is invalid: {self.explain(goal)}")
        prefix = []
        if not self.valid(start):
            fixed = self.fix_start(start)
            if fixed is None:
                raise MotionPlanningError(
                    f"the start configuration is invalid: {self.explain(start)}"
                )
            prefix, start = [start], fixed
        if self.motion_valid(start, goal):
            return PlanResult(np.array([*prefix, start, goal]), time.monotonic() - began)
        for via in self.vias:
            if self.valid(via) and self.motion_valid(start, via) and self.motion_valid(via, goal):
                return PlanResult(np.array([*prefix, start, via, goal]), time.monotonic() - began)
        if not search:
            raise MotionPlanningError("the straight line and every via are blocked")
        dimension = len(start)
        space = ob.RealVectorStateSpace(dimension)
        bounds = ob.RealVectorBounds(dimension)
        for i in range(dimension):
            bounds.setLow(i, float(self.lower[i]))
            bounds.setHigh(i, float(self.upper[i]))
        space.setBounds(bounds)
        setup = og.SimpleSetup(space)
        buffer = np.zeros(dimension)

        def checker(state) -> bool:
            for i in range(dimension):
                buffer[i] = state[i]
            return self.valid(buffer)

        setup.setStateValidityChecker(checker)
        info = setup.getSpaceInformation()
        extent = float(np.linalg.norm(self.upper - self.lower))
        info.setStateValidityCheckingResolution(self.settings.resolution / extent)
        setup.setPlanner(getattr(og, self.settings.planner)(info))
        ompl_start, ompl_goal = space.allocState(), space.allocState()
        for i in range(dimension):
            ompl_start[i], ompl_goal[i] = float(start[i]), float(goal[i])
        setup.setStartAndGoalStates(ompl_start, ompl_goal)
        for _attempt in range(self.settings.attempts):
            solved = setup.solve(self.settings.timeout)
            if setup.haveExactSolutionPath():
                break
            setup.clear()
        else:
            raise MotionPlanningError(
                f"{self.settings.planner} found no path in {self.settings.attempts} x "
                f"{self.settings.timeout:.1f} s ({solved})"
            )
        # Simplified until nothing shortens it, not for a wall-time budget: on a loaded machine
        # a budget is fewer shortcuts, and the arm then follows a longer, jagged path.
        path = setup.getSolutionPath()
        setup.getPathSimplifier().simplifyMax(path)
        waypoints = np.array(
            [[path.getState(i)[j] for j in range(dimension)] for i in range(path.getStateCount())]
        )
        waypoints[0], waypoints[-1] = start, goal
        waypoints = self._shortcut(waypoints)
        return PlanResult(np.array([*prefix, *waypoints]), time.monotonic() - began)

    def fix_start(self, start: np.ndarray) -> np.ndarray | None:
        """A valid state near an invalid start (MoveIt's FixStartStateCollision): the arm
        stopped a hair inside a contact, or just past a planning bound. Random jiggles grow to
        ``JIGGLE_MAX`` rad; the first valid one wins. None if there is none."""
        rng = np.random.default_rng(0)
        clipped = np.clip(start, self.lower, self.upper)
        if self.valid(clipped):
            return clipped
        for attempt in range(JIGGLE_ATTEMPTS):
            scale = JIGGLE_MAX * (attempt + 1) / JIGGLE_ATTEMPTS
            candidate = np.clip(
                clipped + rng.uniform(-scale, scale, len(start)), self.lower, self.upper
            )
            if self.valid(candidate):
                return candidate
        return None

    def _shortcut(self, waypoints: np.ndarray) -> np.ndarray:
        """Drop every waypoint whose neighbours see each other (greedy, from the start)."""
        kept = [waypoints[0]]
        index = 0
        while index < len(waypoints) - 1:
            farthest = index + 1
            for candidate in range(len(waypoints) - 1, index + 1, -1):
                if self.motion_valid(waypoints[index], waypoints[candidate]):
                    farthest = candidate
                    break
            kept.append(waypoints[farthest])
            index = farthest
        return np.array(kept)


def cartesian_path(
    planner: JointPlanner,
    start: np.ndarray,
    position: np.ndarray,
    rotation: np.ndarray,
    ik_settings: IkSettings,
    rng: np.random.Generator,
    allowed: frozenset[str] = frozenset(),
    speeds: np.ndarray | None = None,
) -> CartesianResult:
    """Joint waypoints moving the tool on a straight line (slerped orientation) from where it
    is at ``start`` to ``position``/``rotation``; stops where IK fails, jumps or collides.
    With ``speeds`` (the joints' velocity limits) each step favours the fast joints: the
    torso (0.07 m/s) then moves only where the arm alone cannot follow the line."""
    arm, settings = planner.arm, planner.settings
    planner.allowed = frozenset(allowed)
    # The measured start may sit a hair outside the planning bounds (tracking error).
    start = np.clip(np.asarray(start, float), planner.lower, planner.upper)
    p0, r0 = arm.forward(start)
    length = float(np.linalg.norm(np.asarray(position) - p0))
    steps = max(1, int(np.ceil(length / settings.cartesian_step)))
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix([r0, np.asarray(rotation)]))
    # One IK seed: the previous point; tight tolerances keep the line straight.
    step_settings = IkSettings(
        seeds=1,
        position_tolerance=ik_settings.position_tolerance,
        orientation_tolerance=ik_settings.orientation_tolerance,
        max_iterations=ik_settings.max_iterations,
    )
    # The step minimizes sum((dq_j / speed_j)^2): each joint's share of the step's time.
    # (Weighted by the speeds' square roots the torso took half of a 10 cm descent: 1.7 s.)
    weights = None if speeds is None else np.asarray(speeds, float) / np.max(speeds)
    waypoints, previous = [start], start
    for i in range(1, steps + 1):
        s = i / steps
        target_p = p0 + (np.asarray(position) - p0) * s
        target_r = slerp([s]).as_matrix()[0]
        q = refine(
            arm, previous, target_p, target_r, step_settings, planner.lower, planner.upper,
            weights=weights,
        )  # fmt: skip
        if q is None:
            try:
                q = solve_ik(
                    arm, target_p, target_r, [previous], step_settings, rng, allowed,
                    planner.lower, planner.upper,
                )  # fmt: skip
            except IkError as error:
                return CartesianResult(np.array(waypoints), (i - 1) / steps, str(error))
        jump = float(np.max(np.abs(q - previous)))
        if jump > settings.cartesian_max_jump:
            return CartesianResult(
                np.array(waypoints), (i - 1) / steps, f"a joint jumps {jump:.2f} rad at {s:.0%}"
            )
        if not planner.motion_valid(previous, q):
            return CartesianResult(
                np.array(waypoints), (i - 1) / steps, f"collision at {s:.0%}: {planner.explain(q)}"
            )
        waypoints.append(q)
        previous = q
    return CartesianResult(np.array(waypoints), 1.0, "")
