"""What is wrong with a pose a client sent (NaN, a non-unit or tilted quaternion, absurdly far,
a frame nobody serves): one wording for every server, checked before anything moves."""

from __future__ import annotations

import math
from collections.abc import Sequence

from tiago_routine.util.names import MAP_FRAME

NAVIGATION_FRAMES = ("", MAP_FRAME)  # "" is taken as the map, as move_base does
UNIT_TOLERANCE = 0.01  # |q| may differ from 1 by this
MAX_GOAL_TILT_DEG = 1.0  # a base goal turns about z only (as move_base)
MAX_GOAL_HEIGHT = 1.0  # m: a base goal lies on the floor (move_base drops z; 1e308 is a bug)


def pose_problem(
    position: Sequence[float],
    quaternion_xyzw: Sequence[float],
    planar: bool = False,
    max_distance: float = math.inf,
) -> str:
    """Why the pose cannot be used ("" when it can); ``planar``: a base pose (yaw only);
    ``max_distance``: from the frame's origin."""
    values = [*position, *quaternion_xyzw]
    if not all(math.isfinite(v) for v in values):
        return f"non-finite values {values}"
    x, y, z, w = quaternion_xyzw
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if abs(norm - 1.0) > UNIT_TOLERANCE:
        return f"orientation is not a unit quaternion (norm {norm:.3f})"
    if planar and abs(position[2]) > MAX_GOAL_HEIGHT:
        return f"position z {position[2]:.3g} m: a base goal lies on the floor"
    if planar:
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, 1 - 2 * (x * x + y * y)))))
        if tilt > MAX_GOAL_TILT_DEG:
            return f"orientation's z axis is {tilt:.1f} deg off vertical"
    distance = math.dist(position, (0.0,) * len(position))
    if distance > max_distance:
        return f"position {distance:.3g} m from the origin (at most {max_distance:g})"
    return ""


def navigation_goal_problem(frame_id: str, position, quaternion_xyzw) -> str:
    """A base goal's problem: its frame, then its pose (planar)."""
    if frame_id not in NAVIGATION_FRAMES:
        return f"goal frame {frame_id!r}: only {MAP_FRAME!r} is supported"
    problem = pose_problem(position, quaternion_xyzw, planar=True)
    return f"goal {problem}" if problem else ""
