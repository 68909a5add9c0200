"""Time parameterization of a joint-space path (MoveIt's time_parameterization role), within
every joint's velocity and acceleration limit. A planned path stops at each waypoint: each
segment is a synchronized trapezoidal velocity profile from rest to rest (waypoints of a
simplified plan are few, and no blend cuts a corner near an obstacle). A dense path (a
Cartesian line's IK points) runs through its points, each stretch as fast as its own slopes
allow. No ROS."""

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


TURN_SHARE = 0.5  # of a joint's acceleration a turn's velocity jump may take in one sample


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


def _subdivided(
    points: np.ndarray, max_velocity, max_acceleration, sample_period: float
) -> np.ndarray:
    """Each segment cut into pieces the path speed can change within: at most half a sample
    period long at the segment's speed limit, and no longer than its acceleration covers from
    rest in one sample period. The path speed changes at the pieces' ends only, so a segment
    slow at both ends (a steep stretch for the torso after a turn) speeds up inside it. Uncut,
    the last 1 cm of a lift whose torso moved 7 mm took 4.5 s, and a lift's last 2.6 cm after
    a sharp turn (v 0.002 there, to rest at the end) 14.6 s."""
    out = [points[:1]]
    for start, end in itertools.pairwise(points):
        delta = end - start
        length = float(np.linalg.norm(delta))
        steep = np.maximum(np.abs(delta / length), 1e-12)
        speed = float(np.min(max_velocity / steep))
        accel = float(np.min(max_acceleration / steep))
        piece = min(0.5 * speed * sample_period, 0.5 * accel * sample_period**2)
        count = max(1, int(np.ceil(length / piece)))
        out.append(start + np.outer(np.arange(1, count + 1) / count, delta))
    return np.concatenate(out)


def _through(waypoints, max_velocity, max_acceleration, sample_period) -> TimedTrajectory:
    """Through the polyline's points without stopping, each segment as fast as its own joint
    slopes dq/ds allow (one steep stretch slows that stretch only: a straight line whose torso
    moves near its end), the path speed's changes within the joints' accelerations: the
    velocity limit at each point (the segments' and the turn's), then a forward (accelerating)
    and a backward (braking) pass, constant path acceleration within a segment."""
    steps = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    points = waypoints[np.concatenate([[True], steps > 1e-12])]  # repeated points dropped
    if len(points) < 2:
        return TimedTrajectory(np.zeros(1), waypoints[:1].copy(), np.zeros_like(waypoints[:1]))
    points = _subdivided(points, max_velocity, max_acceleration, sample_period)
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    slopes = np.diff(points, axis=0) / lengths[:, None]  # dq/ds per segment
    steep = np.maximum(np.abs(slopes), 1e-12)
    speed_limit = np.min(max_velocity / steep, axis=1)  # ds/dt per segment
    accel = np.min(max_acceleration / steep, axis=1)  # d2s/dt2 per segment
    count = len(points)
    v = np.empty(count)
    # At a point the slopes change: the joints' velocities jump by the change times the path
    # speed within one sample, which their accelerations bound too.
    turn = np.maximum(np.abs(np.diff(slopes, axis=0)), 1e-12)
    at_turn = np.min(TURN_SHARE * max_acceleration * sample_period / turn, axis=1)
    v[1:-1] = np.minimum(np.minimum(speed_limit[:-1], speed_limit[1:]), at_turn)
    v[0] = v[-1] = 0.0
    for k in range(count - 1):  # forward: from rest, accelerating at most accel
        v[k + 1] = min(v[k + 1], np.sqrt(v[k] ** 2 + 2 * accel[k] * lengths[k]))
    for k in range(count - 2, -1, -1):  # backward: braking to rest
        v[k] = min(v[k], np.sqrt(v[k + 1] ** 2 + 2 * accel[k] * lengths[k]))
    durations = 2 * lengths / (v[:-1] + v[1:])
    knot_times = np.concatenate([[0.0], np.cumsum(durations)])
    times = np.linspace(
        0.0, knot_times[-1], max(2, int(np.ceil(knot_times[-1] / sample_period)) + 1)
    )
    segment = np.clip(np.searchsorted(knot_times, times, side="right") - 1, 0, count - 2)
    tau = times - knot_times[segment]
    rate = (v[segment + 1] - v[segment]) / durations[segment]
    ds = v[segment] + rate * tau
    along = np.minimum(v[segment] * tau + 0.5 * rate * tau**2, lengths[segment])
    positions = points[segment] + slopes[segment] * along[:, None]
    velocities = slopes[segment] * ds[:, None]
    positions[-1], velocities[0], velocities[-1] = points[-1], 0.0, 0.0
    return TimedTrajectory(times, positions, velocities)
