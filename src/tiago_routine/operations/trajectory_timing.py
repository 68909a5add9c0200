"""Time parameterization of a joint-space path (MoveIt's time_parameterization role), within
every joint's velocity and acceleration limit. A planned path stops at each waypoint: each
segment is a synchronized trapezoidal velocity profile from rest to rest (waypoints of a
simplified plan are few, and no blend cuts a corner near an obstacle). A dense path (a
Cartesian line's IK points) runs through its points on one trapezoid along its length. No ROS."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TimedTrajectory:
    times: np.ndarray  # (N,) s from the start
    positions: np.ndarray  # (N, J)
    velocities: np.ndarray  # (N, J)

    @property
    def duration(self) -> float:
        return float(self.times[-1])


def _profile(limit_v: float, limit_a: float) -> tuple[float, float, float]:
    """Unit-distance trapezoid under (v, a): (peak speed, ramp time, total time)."""
    if limit_v * limit_v / limit_a >= 1.0:  # triangular: never reaches limit_v
        ramp = np.sqrt(1.0 / limit_a)
        return limit_a * ramp, ramp, 2.0 * ramp
    ramp = limit_v / limit_a
    return limit_v, ramp, 1.0 / limit_v + ramp


def _segment(duration_parts, s_samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """s(t) and ds/dt of the unit trapezoid at times ``s_samples``."""
    peak, ramp, total = duration_parts
    t = s_samples
    accel = peak / ramp
    s = np.where(
        t < ramp,
        0.5 * accel * t**2,
        np.where(
            t < total - ramp,
            0.5 * accel * ramp**2 + peak * (t - ramp),
            1.0 - 0.5 * accel * (total - t) ** 2,
        ),
    )
    ds = np.where(t < ramp, accel * t, np.where(t < total - ramp, peak, accel * (total - t)))
    return np.clip(s, 0.0, 1.0), np.clip(ds, 0.0, None)


def time_parameterize(
    waypoints: np.ndarray,
    max_velocity: np.ndarray,
    max_acceleration: np.ndarray,
    sample_period: float = 0.05,
    stop_at_waypoints: bool = True,
) -> TimedTrajectory:
    """Samples every ``sample_period`` s (and at each waypoint when stopping there) of the
    path through ``waypoints`` (N, J); limits per joint."""
    waypoints = np.asarray(waypoints, float)
    if waypoints.ndim != 2 or len(waypoints) < 1:
        raise ValueError("waypoints must be an (N, J) array with N >= 1")
    if not np.all(np.isfinite(waypoints)):
        raise ValueError("waypoints must be finite")
    if np.any(np.asarray(max_velocity) <= 0) or np.any(np.asarray(max_acceleration) <= 0):
        raise ValueError("velocity and acceleration limits must be positive")
    if not stop_at_waypoints and len(waypoints) > 2:
        return _through(waypoints, max_velocity, max_acceleration, sample_period)
    times, positions, velocities = [0.0], [waypoints[0]], [np.zeros(waypoints.shape[1])]
    elapsed = 0.0
    for start, end in itertools.pairwise(waypoints):
        delta = end - start
        moving = np.abs(delta) > 1e-9
        if not moving.any():
            continue
        # Along s in [0, 1] joint j moves delta_j * s: its limits bound ds/dt and d2s/dt2.
        limit_v = float(np.min(max_velocity[moving] / np.abs(delta[moving])))
        limit_a = float(np.min(max_acceleration[moving] / np.abs(delta[moving])))
        parts = _profile(limit_v, limit_a)
        total = parts[2]
        count = max(2, int(np.ceil(total / sample_period)) + 1)
        local = np.linspace(0.0, total, count)[1:]
        s, ds = _segment(parts, local)
        for t, si, dsi in zip(local, s, ds, strict=True):
            times.append(elapsed + t)
            positions.append(start + delta * si)
            velocities.append(delta * dsi)
        velocities[-1] = np.zeros_like(delta)
        positions[-1] = end.copy()
        elapsed += total
    return TimedTrajectory(np.array(times), np.array(positions), np.array(velocities))


def _through(waypoints, max_velocity, max_acceleration, sample_period) -> TimedTrajectory:
    """One trapezoid along the polyline's joint-space length s in [0, 1]; each joint's
    steepest slope dq/ds over the path bounds ds/dt and d2s/dt2."""
    lengths = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    total_length = float(lengths.sum())
    if total_length < 1e-9:
        return TimedTrajectory(np.zeros(1), waypoints[:1].copy(), np.zeros_like(waypoints[:1]))
    knots = np.concatenate([[0.0], np.cumsum(lengths) / total_length])
    keep = np.concatenate([[True], np.diff(knots) > 1e-12])
    knots, points = knots[keep], waypoints[keep]
    slopes = np.diff(points, axis=0) / np.diff(knots)[:, None]  # dq/ds per segment
    steepest = np.max(np.abs(slopes), axis=0)
    moving = steepest > 1e-9
    limit_v = float(np.min(max_velocity[moving] / steepest[moving]))
    limit_a = float(np.min(max_acceleration[moving] / steepest[moving]))
    parts = _profile(limit_v, limit_a)
    count = max(2, int(np.ceil(parts[2] / sample_period)) + 1)
    times = np.linspace(0.0, parts[2], count)
    s, ds = _segment(parts, times)
    positions = np.column_stack([np.interp(s, knots, points[:, j]) for j in range(points.shape[1])])
    segment = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, len(slopes) - 1)
    velocities = slopes[segment] * ds[:, None]
    velocities[0] = velocities[-1] = 0.0
    positions[-1] = points[-1]
    return TimedTrajectory(times, positions, velocities)
