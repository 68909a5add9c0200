"""Inverse kinematics of the planning group: bounded least squares (scipy, trust region
reflective) on MuJoCo's Jacobians, from several seeds, joint limits respected, colliding
solutions rejected. No ROS."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from tiago_routine.errors import TiagoRoutineError
from tiago_routine.operations.arm_model import ArmModel
from tiago_routine.util.settings import from_section

ORIENTATION_WEIGHT = 0.2  # m of position error worth one radian of orientation error
DLS_DAMPING = 1e-3  # damped least squares' lambda (m): keeps steps bounded near singularities
SOLVER_TOLERANCE = 1e-6  # least squares' relative step and cost change that end a seed


class IkError(TiagoRoutineError):
    """No collision-free solution within the tolerances from any seed."""


@dataclass(frozen=True)
class IkSettings:
    seeds: int = 12
    position_tolerance: float = 0.002
    orientation_tolerance: float = 0.0175
    max_iterations: int = 60

    @classmethod
    def from_config(cls, config: dict) -> IkSettings:
        return from_section(cls, config)


def pose_error(arm: ArmModel, q: np.ndarray, position, rotation) -> tuple[float, float]:
    """(m, rad) between the tool at ``q`` and the target."""
    p, r = arm.forward(q)
    angle = np.linalg.norm(Rotation.from_matrix(r @ np.asarray(rotation).T).as_rotvec())
    return float(np.linalg.norm(p - position)), float(angle)


def refine(
    arm: ArmModel,
    seed: np.ndarray,
    position: np.ndarray,
    rotation: np.ndarray,
    settings: IkSettings,
    lower: np.ndarray,
    upper: np.ndarray,
    iterations: int = 10,
    weights: np.ndarray | None = None,
) -> np.ndarray | None:
    """Damped least squares from a nearby ``seed`` (a Cartesian line's previous point): a few
    Newton steps on MuJoCo's Jacobian, clamped to the bounds; None if it does not converge
    within the tolerances (the caller falls back to ``solve_ik``). With ``weights`` (per
    joint) the step is the weighted least-norm one: a joint of weight w moves w² as readily."""
    target = Rotation.from_matrix(np.asarray(rotation, float))
    q = np.clip(np.asarray(seed, float), lower, upper)
    weight = np.array([1.0, 1.0, 1.0, ORIENTATION_WEIGHT, ORIENTATION_WEIGHT, ORIENTATION_WEIGHT])
    for _ in range(iterations):
        p, r = arm.forward(q)
        rotation_error = (target * Rotation.from_matrix(r).inv()).as_rotvec()
        if (
            np.linalg.norm(p - position) <= settings.position_tolerance / 4
            and np.linalg.norm(rotation_error) <= settings.orientation_tolerance / 4
        ):
            return q
        error = np.concatenate([position - p, rotation_error]) * weight
        jac = arm.jacobian(q) * weight[:, None]
        if weights is not None:
            jac = jac * weights[None, :]  # solve for q / w, then scale the step back
        step = jac.T @ np.linalg.solve(jac @ jac.T + DLS_DAMPING**2 * np.eye(6), error)
        if weights is not None:
            step = step * weights
        q = np.clip(q + step, lower, upper)
    distance, angle = pose_error(arm, q, position, rotation)
    if distance <= settings.position_tolerance and angle <= settings.orientation_tolerance:
        return q
    return None


def solve_ik(
    arm: ArmModel,
    position: np.ndarray,
    rotation: np.ndarray,
    seeds: list[np.ndarray],
    settings: IkSettings,
    rng: np.random.Generator,
    allowed: frozenset[str] = frozenset(),
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
) -> np.ndarray:
    """A collision-free joint vector putting the tool at ``position``/``rotation``
    (base_footprint): the given seeds first, then random ones, up to ``settings.seeds``.

    Raises IkError with the best pose error and the collisions met."""
    position = np.asarray(position, float)
    if (gap := arm.beyond_reach(position)) > 0:
        raise IkError(
            f"the tool at {np.round(position, 3).tolist()} is {gap * 1000:.0f} mm beyond the "
            "arm's reach"
        )
    target = Rotation.from_matrix(np.asarray(rotation, float))
    lower = arm.lower if lower is None else lower
    upper = arm.upper if upper is None else upper

    def residual(q: np.ndarray) -> np.ndarray:
        p, r = arm.forward(q)
        error = (Rotation.from_matrix(r) * target.inv()).as_rotvec()
        return np.concatenate([p - position, ORIENTATION_WEIGHT * error])

    def jacobian(q: np.ndarray) -> np.ndarray:
        jac = arm.jacobian(q)
        jac[3:] *= ORIENTATION_WEIGHT
        return jac

    def close_enough(intermediate_result) -> None:
        """Stops the solver at a quarter of the tolerances (as ``refine`` does): converging
        near the joint limits, it would take its every evaluation to reach 1e-6 m."""
        error = intermediate_result.fun
        if (
            np.linalg.norm(error[:3]) <= settings.position_tolerance / 4
            and np.linalg.norm(error[3:]) <= ORIENTATION_WEIGHT * settings.orientation_tolerance / 4
        ):
            raise StopIteration

    candidates = [np.clip(np.asarray(s, float), lower, upper) for s in seeds]
    while len(candidates) < max(settings.seeds, len(seeds)):
        candidates.append(rng.uniform(lower, upper))
    best, collisions = (np.inf, np.inf), set()
    for seed in candidates:
        result = least_squares(
            residual,
            seed,
            jac=jacobian,
            bounds=(lower, upper),
            method="trf",
            max_nfev=settings.max_iterations,
            # a cost that stalls (an unreachable pose, a local minimum) ends the seed early
            xtol=SOLVER_TOLERANCE,
            ftol=SOLVER_TOLERANCE,
            callback=close_enough,
        )
        q = result.x
        error = pose_error(arm, q, position, target.as_matrix())
        if error[0] > settings.position_tolerance or error[1] > settings.orientation_tolerance:
            best = min(best, error)
            continue
        hits = arm.collisions(q, allowed)
        if not hits:
            return q
        collisions.update(str(h) for h in hits[:2])
    if collisions:
        raise IkError(
            f"every solution for the tool at {np.round(position, 3).tolist()} collides: "
            + "; ".join(sorted(collisions)[:4])
        )
    raise IkError(
        f"no IK solution for the tool at {np.round(position, 3).tolist()} from "
        f"{len(candidates)} seeds: best {best[0] * 1000:.0f} mm / {np.degrees(best[1]):.1f} deg off"
    )
