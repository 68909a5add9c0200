"""Test-only helpers on the raw MuJoCo world: set joints, a small IK, step with servo targets.

Not the routine's planner (that is Node C's); just enough to put the gripper somewhere.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

ARM_TORSO = ("torso_lift_joint", *(f"arm_{i}_joint" for i in range(1, 8)))
FINGERS = ("gripper_right_finger_joint", "gripper_left_finger_joint")
CONVERGED = 1e-5  # solve_ik's residual norm that ends a start: 1 um (weighted x 10), 0.01 mrad


def set_joints(model, data, values: dict[str, float], hold: bool = True) -> None:
    """Set joint positions (and, with hold, their position servos' targets) then forward."""
    for name, value in values.items():
        data.qpos[model.joint(name).qposadr[0]] = value
        data.qvel[model.joint(name).dofadr[0]] = 0.0
        if hold:
            data.ctrl[model.actuator(f"{name}_position").id] = value
    mujoco.mj_forward(model, data)


def set_base(model, data, x: float, y: float, yaw: float) -> None:
    for name, value in zip(
        ("base_x_joint", "base_y_joint", "base_yaw_joint"), (x, y, yaw), strict=True
    ):
        data.qpos[model.joint(name).qposadr[0]] = value
    mujoco.mj_forward(model, data)


def frame_pose(data, body: str) -> tuple[np.ndarray, np.ndarray]:
    return data.body(body).xpos.copy(), data.body(body).xmat.reshape(3, 3).copy()


def solve_ik(
    model,
    data,
    body: str,
    target_pos,
    target_rot,
    seed: dict[str, float],
    restarts: int = 30,
    rng_seed: int = 0,
) -> dict:
    """Joint values of ARM_TORSO putting ``body`` at the target pose (least squares on FK),
    from ``seed`` first and then from random restarts."""
    scratch = mujoco.MjData(model)
    scratch.qpos[:] = data.qpos
    addresses = [model.joint(n).qposadr[0] for n in ARM_TORSO]
    low = np.array([model.joint(n).range[0] for n in ARM_TORSO]) + 1e-3
    high = np.array([model.joint(n).range[1] for n in ARM_TORSO]) - 1e-3

    def residual(q):
        scratch.qpos[addresses] = q
        mujoco.mj_kinematics(model, scratch)
        pos = scratch.body(body).xpos
        rot = scratch.body(body).xmat.reshape(3, 3)
        rot_error = Rotation.from_matrix(target_rot.T @ rot).as_rotvec()
        return np.concatenate([(pos - target_pos) * 10.0, rot_error])

    dofs = [model.joint(n).dofadr[0] for n in ARM_TORSO]
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    body_id = model.body(body).id

    def jacobian(q):
        """Exact for the position; for the rotation at small errors (the angular velocity's
        Jacobian in the target's frame)."""
        scratch.qpos[addresses] = q
        mujoco.mj_kinematics(model, scratch)
        mujoco.mj_comPos(model, scratch)
        mujoco.mj_jacBody(model, scratch, jacp, jacr, body_id)
        return np.vstack([jacp[:, dofs] * 10.0, target_rot.T @ jacr[:, dofs]])

    def converged(intermediate_result) -> None:
        if np.linalg.norm(intermediate_result.fun) < CONVERGED:
            raise StopIteration

    rng = np.random.default_rng(rng_seed)
    starts = [np.clip([seed[n] for n in ARM_TORSO], low, high)]
    starts += [rng.uniform(low, high) for _ in range(restarts)]
    best = None
    for start in starts:
        solution = least_squares(
            residual,
            start,
            jac=jacobian,
            bounds=(low, high),
            xtol=1e-10,
            ftol=1e-10,
            callback=converged,
        )
        if best is None or solution.cost < best.cost:
            best = solution
        if np.linalg.norm(solution.fun) < CONVERGED:
            break
    if np.linalg.norm(best.fun) > 1e-3:
        raise RuntimeError(f"IK did not converge: residual {np.linalg.norm(best.fun):.4f}")
    return dict(zip(ARM_TORSO, best.x, strict=True))


def step_toward(model, data, targets: dict[str, float], duration: float) -> None:
    """Move position servos linearly to ``targets`` over ``duration`` sim seconds, stepping."""
    ids = {n: model.actuator(f"{n}_position").id for n in targets}
    start = {n: data.ctrl[i] for n, i in ids.items()}
    steps = max(1, math.ceil(duration / model.opt.timestep))
    for k in range(1, steps + 1):
        alpha = k / steps
        for name, index in ids.items():
            data.ctrl[index] = start[name] + alpha * (targets[name] - start[name])
        mujoco.mj_step(model, data)


def settle(model, data, duration: float) -> None:
    for _ in range(int(duration / model.opt.timestep)):
        mujoco.mj_step(model, data)


def pointing_down(yaw: float) -> np.ndarray:
    """Rotation of gripper_grasping_frame with its x (approach) axis along world -z and its
    y (finger opening) axis at ``yaw`` in the horizontal plane."""
    y_axis = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    x_axis = np.array([0.0, 0.0, -1.0])
    return np.column_stack([x_axis, y_axis, np.cross(x_axis, y_axis)])
