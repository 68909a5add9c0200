"""Joint trajectory execution as ros_control's joint_trajectory_controller does it (pure).

``validate_trajectory`` checks a goal before anything moves and returns control_msgs' error
code with a reason; ``ActiveTrajectory`` interpolates it (cubic Hermite through the points,
starting from where the joints are) and judges path and goal tolerances against the measured
state at each step. A controller that may stall (the gripper closing on an object) counts a
stall after the trajectory's end as success.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

# control_msgs/FollowJointTrajectoryResult codes (mirrored so this module needs no ROS).
SUCCESSFUL = 0
INVALID_GOAL = -1
INVALID_JOINTS = -2
OLD_HEADER_TIMESTAMP = -3
PATH_TOLERANCE_VIOLATED = -4
GOAL_TOLERANCE_VIOLATED = -5

MAX_POINTS = 10000  # a goal with more points is refused (bounded work per goal)
LIMIT_EPSILON = 1e-6  # positions this far past a limit still count as on it


@dataclass(frozen=True)
class ControllerSpec:
    """One trajectory controller: its joints in order, their limits and its tolerances."""

    name: str
    joints: tuple[str, ...]
    limits: dict[str, tuple[float, float]]
    goal_tolerance: float
    goal_time: float
    stall_velocity: float | None = None
    stall_time: float = 0.1


@dataclass(frozen=True)
class TrajectoryPoint:
    positions: tuple[float, ...]
    velocities: tuple[float, ...]
    time_from_start: float


@dataclass
class Outcome:
    """How a trajectory ended: a control_msgs error code and a human-readable reason."""

    code: int
    message: str

    @property
    def ok(self) -> bool:
        return self.code == SUCCESSFUL


def validate_trajectory(
    spec: ControllerSpec,
    joint_names: list[str],
    points: list[TrajectoryPoint],
    tolerance_names: list[str] = (),
) -> Outcome | None:
    """None if the goal may run, else the Outcome that rejects it (nothing may move then)."""
    if not joint_names:
        return Outcome(INVALID_JOINTS, f"{spec.name}: no joint names; expects {list(spec.joints)}")
    if len(set(joint_names)) != len(joint_names):
        return Outcome(INVALID_JOINTS, f"{spec.name}: duplicate joint names {joint_names}")
    unknown = [n for n in joint_names if n not in spec.joints]
    if unknown:
        return Outcome(
            INVALID_JOINTS, f"{spec.name}: unknown joints {unknown}; expects {list(spec.joints)}"
        )
    missing = [n for n in spec.joints if n not in joint_names]
    if missing:
        return Outcome(INVALID_JOINTS, f"{spec.name}: joints {missing} missing from the goal")
    bad_tolerances = [n for n in tolerance_names if n not in spec.joints]
    if bad_tolerances:
        return Outcome(
            INVALID_JOINTS, f"{spec.name}: tolerances for unknown joints {bad_tolerances}"
        )
    if not points:
        return Outcome(INVALID_GOAL, f"{spec.name}: the trajectory has no points")
    if len(points) > MAX_POINTS:
        return Outcome(INVALID_GOAL, f"{spec.name}: {len(points)} points, at most {MAX_POINTS}")
    previous = -math.inf
    for index, point in enumerate(points):
        where = f"{spec.name}: point {index}"
        if len(point.positions) != len(joint_names):
            return Outcome(
                INVALID_GOAL,
                f"{where} has {len(point.positions)} positions for {len(joint_names)} joints",
            )
        if point.velocities and len(point.velocities) != len(joint_names):
            return Outcome(
                INVALID_GOAL,
                f"{where} has {len(point.velocities)} velocities for {len(joint_names)} joints",
            )
        values = list(point.positions) + list(point.velocities) + [point.time_from_start]
        if not all(math.isfinite(v) for v in values):
            return Outcome(INVALID_GOAL, f"{where} holds a NaN or infinite value")
        if point.time_from_start < 0.0:
            return Outcome(
                INVALID_GOAL, f"{where}: negative time_from_start {point.time_from_start}"
            )
        if point.time_from_start <= previous:
            return Outcome(
                INVALID_GOAL,
                f"{where}: time_from_start {point.time_from_start} "
                f"does not increase (previous {previous})",
            )
        previous = point.time_from_start
        for name, value in zip(joint_names, point.positions, strict=True):
            low, high = spec.limits[name]
            if not low - LIMIT_EPSILON <= value <= high + LIMIT_EPSILON:
                return Outcome(
                    INVALID_GOAL,
                    f"{where}: {name} = {value:.4f} outside its limits [{low:.4f}, {high:.4f}]",
                )
    return None


def _hermite_coefficients(times: np.ndarray, positions: np.ndarray, velocities: np.ndarray):
    """Each segment's cubic Hermite spline as polynomial coefficients in its fraction s
    ((K, 4, J): the terms in 1, s, s**2, s**3), so that a physics step evaluates it with one
    product instead of rebuilding the Hermite basis joint by joint."""
    durations = np.diff(times)[:, None]
    p0, p1 = positions[:-1], positions[1:]
    m0, m1 = velocities[:-1] * durations, velocities[1:] * durations
    return np.stack([p0, m0, -3 * p0 - 2 * m0 + 3 * p1 - m1, 2 * p0 + m0 - 2 * p1 + m1], axis=1)


@dataclass
class ActiveTrajectory:
    """A validated trajectory being followed, in the controller's joint order."""

    spec: ControllerSpec
    start_time: float
    times: np.ndarray  # knot times since start (the first knot: the state at start)
    positions: np.ndarray  # knots x joints
    velocities: np.ndarray
    path_tolerance: np.ndarray  # per joint, 0 = unchecked
    goal_tolerance: np.ndarray
    goal_time_tolerance: float
    _stalled_since: float | None = field(default=None, repr=False)
    _coefficients: np.ndarray = field(init=False, repr=False)
    _knot_times: list = field(init=False, repr=False)
    _last: tuple = field(default=(None, None), init=False, repr=False)

    def __post_init__(self) -> None:
        self._coefficients = _hermite_coefficients(self.times, self.positions, self.velocities)
        self._knot_times = self.times.tolist()

    @classmethod
    def start(
        cls,
        spec: ControllerSpec,
        joint_names: list[str],
        points: list[TrajectoryPoint],
        now: float,
        current: np.ndarray,
        path_tolerance: dict[str, float] | None = None,
        goal_tolerance: dict[str, float] | None = None,
        goal_time_tolerance: float = 0.0,
    ) -> ActiveTrajectory:
        order = [joint_names.index(n) for n in spec.joints]
        times = [0.0] + [p.time_from_start for p in points]
        positions = [np.asarray(current, float)] + [np.asarray(p.positions)[order] for p in points]
        given = [None] + [np.asarray(p.velocities)[order] if p.velocities else None for p in points]
        knots = np.array(positions)
        velocities = np.zeros_like(knots)
        for k in range(1, len(knots)):
            if given[k] is not None:
                velocities[k] = given[k]
            elif k < len(knots) - 1:
                before = (knots[k] - knots[k - 1]) / max(times[k] - times[k - 1], 1e-9)
                after = (knots[k + 1] - knots[k]) / max(times[k + 1] - times[k], 1e-9)
                # Average slope where the motion continues, zero where it turns back.
                velocities[k] = np.where(before * after > 0, 0.5 * (before + after), 0.0)
        path = np.array([(path_tolerance or {}).get(n, 0.0) for n in spec.joints])
        goal = np.array(
            [(goal_tolerance or {}).get(n, 0.0) or spec.goal_tolerance for n in spec.joints]
        )
        return cls(
            spec=spec,
            start_time=now,
            times=np.array(times),
            positions=knots,
            velocities=velocities,
            path_tolerance=path,
            goal_tolerance=goal,
            goal_time_tolerance=goal_time_tolerance or spec.goal_time,
        )

    @property
    def end_time(self) -> float:
        return self.start_time + float(self.times[-1])

    def desired(self, now: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired positions and velocities at sim time ``now`` (the controller asks twice a
        physics step for the same instant: before it, to command, and after it, to check)."""
        if self._last[0] == now:
            return self._last[1]
        t = now - self.start_time
        knots = self._knot_times
        if t >= knots[-1]:
            result = self.positions[-1].copy(), np.zeros(self.positions.shape[1])
        else:
            k = max(bisect.bisect_right(knots, t) - 1, 0)
            duration = knots[k + 1] - knots[k]
            if duration <= 0.0:
                result = self.positions[k + 1].copy(), self.velocities[k + 1].copy()
            else:
                s = (t - knots[k]) / duration
                terms = self._coefficients[k]
                result = (
                    np.array((1.0, s, s * s, s * s * s)) @ terms,
                    np.array((0.0, 1.0 / duration, 2.0 * s / duration, 3.0 * s * s / duration))
                    @ terms,
                )
        self._last = (now, result)
        return result

    def check(self, now: float, actual: np.ndarray, speed: np.ndarray) -> Outcome | None:
        """None while running; the Outcome once the trajectory has succeeded or failed."""
        desired, _ = self.desired(now)
        error = np.abs(actual - desired)
        if now < self.end_time:
            violated = (self.path_tolerance > 0) & (error > self.path_tolerance)
            if violated.any():
                j = int(np.argmax(violated))
                return Outcome(
                    PATH_TOLERANCE_VIOLATED,
                    f"{self.spec.name}: {self.spec.joints[j]} off its path by "
                    f"{error[j]:.4f} (tolerance {self.path_tolerance[j]:.4f})",
                )
            return None
        final_error = np.abs(actual - self.positions[-1])
        if (final_error <= self.goal_tolerance).all():
            return Outcome(
                SUCCESSFUL,
                f"{self.spec.name}: reached the goal (max error {final_error.max():.4f})",
            )
        if self.spec.stall_velocity is not None:
            if (np.abs(speed) < self.spec.stall_velocity).all():
                self._stalled_since = self._stalled_since if self._stalled_since else now
                if now - self._stalled_since >= self.spec.stall_time:
                    positions = ", ".join(
                        f"{n} {q:.4f}" for n, q in zip(self.spec.joints, actual, strict=True)
                    )
                    return Outcome(
                        SUCCESSFUL, f"{self.spec.name}: stalled (holding) at {positions}"
                    )
            else:
                self._stalled_since = None
        if now > self.end_time + self.goal_time_tolerance:
            j = int(np.argmax(final_error - self.goal_tolerance))
            return Outcome(
                GOAL_TOLERANCE_VIOLATED,
                f"{self.spec.name}: {self.spec.joints[j]} is {final_error[j]:.4f} "
                f"from its goal after the goal time (tolerance "
                f"{self.goal_tolerance[j]:.4f})",
            )
        return None
