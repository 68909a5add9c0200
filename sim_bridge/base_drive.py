"""The mobile base controller's command shaping and the drifting odometry (pure, no ROS).

DiffDriveCommand clamps (v, omega) to TIAGo's limits, limits acceleration and stops after the
cmd_vel timeout, as diff_drive_controller does. Odometry integrates the base's measured motion
with a multiplicative scale error, so it drifts from the ground truth as wheel odometry does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class BaseLimits:
    max_linear_velocity: float = 1.0
    max_reverse_velocity: float = 0.2
    max_angular_velocity: float = 2.09
    max_linear_acceleration: float = 1.0
    max_angular_acceleration: float = 2.09
    cmd_vel_timeout: float = 0.25

    @classmethod
    def from_config(cls, config: dict) -> BaseLimits:
        return cls(**{k: float(v) for k, v in config.items() if k in cls.__dataclass_fields__})


def _step_toward(current: float, target: float, max_change: float) -> float:
    return current + max(-max_change, min(max_change, target - current))


class DiffDriveCommand:
    """Turns cmd_vel messages into the (v, omega) the base follows at each physics step."""

    def __init__(self, limits: BaseLimits | None = None) -> None:
        self.limits = limits or BaseLimits()
        self._target = (0.0, 0.0)
        self._last_command_time = -math.inf
        self.linear = 0.0
        self.angular = 0.0

    def command(self, linear: float, angular: float, now: float) -> None:
        """A new cmd_vel at sim time ``now``; non-finite values count as a stop."""
        if not (math.isfinite(linear) and math.isfinite(angular)):
            linear = angular = 0.0
        limits = self.limits
        linear = max(-limits.max_reverse_velocity, min(limits.max_linear_velocity, linear))
        angular = max(-limits.max_angular_velocity, min(limits.max_angular_velocity, angular))
        self._target = (linear, angular)
        self._last_command_time = now

    def stop(self) -> None:
        self._target = (0.0, 0.0)

    @property
    def last_command_time(self) -> float:
        return self._last_command_time

    def command_age(self, now: float) -> float | None:
        """Sim s since the last command while it asks the base to move (None while it asks
        for a stop, or the timeout has stopped the base)."""
        age = now - self._last_command_time
        if self._target == (0.0, 0.0) or age > self.limits.cmd_vel_timeout:
            return None
        return age

    def update(self, now: float, dt: float) -> tuple[float, float]:
        """The velocities for the step ending at ``now``: ramped toward the target, zero after
        the timeout."""
        if now - self._last_command_time > self.limits.cmd_vel_timeout:
            self._target = (0.0, 0.0)
        self.linear = _step_toward(
            self.linear, self._target[0], self.limits.max_linear_acceleration * dt
        )
        self.angular = _step_toward(
            self.angular, self._target[1], self.limits.max_angular_acceleration * dt
        )
        return self.linear, self.angular


class Odometry:
    """Dead reckoning from the base's measured (v, omega), with scale errors (the drift)."""

    def __init__(
        self,
        x: float = 0.0,
        y: float = 0.0,
        yaw: float = 0.0,
        linear_scale_error: float = 0.0,
        angular_scale_error: float = 0.0,
    ) -> None:
        self.x, self.y, self.yaw = x, y, yaw
        self.linear_scale = 1.0 + linear_scale_error
        self.angular_scale = 1.0 + angular_scale_error
        self.linear = 0.0
        self.angular = 0.0

    def integrate(self, linear: float, angular: float, dt: float) -> None:
        """Advance by the measured velocities over ``dt`` (midpoint rule)."""
        self.linear, self.angular = linear * self.linear_scale, angular * self.angular_scale
        heading = self.yaw + 0.5 * self.angular * dt
        self.x += self.linear * math.cos(heading) * dt
        self.y += self.linear * math.sin(heading) * dt
        self.yaw = math.atan2(
            math.sin(self.yaw + self.angular * dt), math.cos(self.yaw + self.angular * dt)
        )

    def follow_teleport(self, before: Pose2, after: Pose2) -> None:
        """The robot was moved from ``before`` to ``after`` (world frame) without driving: keep
        the odom frame fixed in the world, so that odom -> base_footprint follows the jump."""
        odom_in_world = compose(before, inverse((self.x, self.y, self.yaw)))
        self.x, self.y, self.yaw = compose(inverse(odom_in_world), after)


Pose2 = tuple[float, float, float]


def compose(a: Pose2, b: Pose2) -> Pose2:
    """a * b for planar poses (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    yaw = a[2] + b[2]
    return (
        a[0] + c * b[0] - s * b[1],
        a[1] + s * b[0] + c * b[1],
        math.atan2(math.sin(yaw), math.cos(yaw)),
    )


def inverse(a: Pose2) -> Pose2:
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], -a[2])
