"""HeadPointing: the pan and tilt that point the head camera's optical axis at a point (no ROS).

The head's kinematics come from the robot description (``/robot_description_mjcf``, compiled
with MuJoCo), so the camera's offsets from the pan and tilt axes are the model's, not numbers
written here. Targets are given in ``torso_lift_link``, the head's parent, and the solution is
found by least squares on the angle between the optical axis and the ray to the target,
within the joints' limits.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from scipy.optimize import least_squares

from tiago_routine.errors import TiagoRoutineError
from tiago_routine.util.names import CAMERA_FRAME, HEAD_JOINTS, TORSO_FRAME

AIM_TOLERANCE_RAD = math.radians(1.0)


class HeadPointingError(TiagoRoutineError):
    """The camera cannot look at a target (behind the head, or beyond the joint limits)."""


class HeadPointing:
    """Solves look-at for TIAGo's head on a kinematic model of the robot."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self._addresses = [model.joint(n).qposadr[0] for n in HEAD_JOINTS]
        self.limits = np.array([model.joint(n).range for n in HEAD_JOINTS])
        self._optical = model.body(CAMERA_FRAME).id
        self._parent = model.body(TORSO_FRAME).id

    def optical_pose(self, pan: float, tilt: float) -> tuple[np.ndarray, np.ndarray]:
        """The optical frame in torso_lift_link: origin and rotation matrix."""
        self.data.qpos[self._addresses] = (pan, tilt)
        mujoco.mj_kinematics(self.model, self.data)
        parent_rotation = self.data.xmat[self._parent].reshape(3, 3)
        origin = parent_rotation.T @ (self.data.xpos[self._optical] - self.data.xpos[self._parent])
        rotation = parent_rotation.T @ self.data.xmat[self._optical].reshape(3, 3)
        return origin, rotation

    def aim_error(self, pan: float, tilt: float, target: np.ndarray) -> float:
        """Angle (rad) between the optical axis and the ray from the camera to ``target``."""
        origin, rotation = self.optical_pose(pan, tilt)
        ray = target - origin
        return float(np.arccos(np.clip(rotation[:, 2] @ ray / np.linalg.norm(ray), -1.0, 1.0)))

    def look_at(self, target: np.ndarray, tolerance: float | None = None) -> tuple[float, float]:
        """(pan, tilt) pointing the camera at ``target`` (torso_lift_link, metres).

        Raises HeadPointingError when no pan and tilt within the limits aim within
        ``tolerance`` (rad; default AIM_TOLERANCE_RAD, 1 degree).
        """
        tolerance = AIM_TOLERANCE_RAD if tolerance is None else tolerance
        target = np.asarray(target, dtype=float)

        def residual(angles: np.ndarray) -> np.ndarray:
            origin, rotation = self.optical_pose(*angles)
            ray = (target - origin) / np.linalg.norm(target - origin)
            # In the optical frame the target should lie on +z: x and y of the ray vanish.
            local = rotation.T @ ray
            return np.array([local[0], local[1], 0.1 * max(0.0, -local[2])])

        # Aimed down the ray: from a level start the solver stays at pan and tilt 0, 47
        # degrees off, for a target straight ahead (y near zero but not zero).
        start = np.array(
            [math.atan2(target[1], target[0] - 0.2), math.atan2(target[2], math.hypot(*target[:2]))]
        )
        start = np.clip(start, self.limits[:, 0] + 1e-6, self.limits[:, 1] - 1e-6)
        solution = least_squares(residual, start, bounds=(self.limits[:, 0], self.limits[:, 1]))
        pan, tilt = (float(v) for v in solution.x)
        error = self.aim_error(pan, tilt, target)
        if error > tolerance:
            raise HeadPointingError(
                f"cannot look at {np.round(target, 3).tolist()} in {TORSO_FRAME}: best aim "
                f"is {math.degrees(error):.1f} deg off at pan {pan:.2f}, tilt {tilt:.2f} "
                f"(limits pan {self.limits[0].round(3).tolist()}, "
                f"tilt {self.limits[1].round(3).tolist()})"
            )
        return pan, tilt
