"""The local controller of move_base: follows the global plan with a look-ahead point (pure
pursuit), within the base's limits, slowing where clearance is low, stopping for anything
inside the footprint plus a margin along the next stretch of travel, and finishing with a
slow straight approach and a turn to the goal's yaw. Pure: poses and clearances in, (v, w)
out."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tiago_routine.operations.global_planner import densify

HEADING_TURN_IN_PLACE = 0.7  # rad: with the look-ahead further off the heading, turn first
CHECK_HORIZON_S = 0.6  # s of travel checked by the stop rule
CHECK_MIN_DISTANCE = 0.15  # m checked ahead even when slow
YAW_GAIN = 2.0
MIN_ANGULAR = 0.15  # rad/s, so the last degrees of a turn finish
# The turn to the goal's yaw brakes at this share of the angular acceleration (the rest is
# margin for the control loop's latency): w = sqrt(2 share a |error|), the quickest stop.
ALIGN_BRAKING_SHARE = 0.5
# The approach to the goal brakes at this share of the linear acceleration (the rest covers
# the base's lag behind its commands): from full speed the law v = gain * d alone asked
# 1.6 m/s² at the fine approach's edge, and the base passed a goal by 4 cm.
BRAKING_SHARE = 0.8
# m: this near the goal the base steers in with the goal up to NEAR_HEADING off its heading
# (beyond: it turns to face it first, then to the goal's yaw: 5 s for the last 7 cm), and
# backs up to a goal it has passed (the laser does not see behind; turning round to drive
# 4 cm and turning back took 7 s)
NEAR_GOAL = 0.1
NEAR_HEADING = math.radians(60)
APPROACH_HEADING = math.radians(20)  # further out the fine approach drives straight at it
PLAN_SPACING = 0.05  # m between the followed plan's points
# The map's walls are passed at full speed only where the plan runs straight: within this
# stretch ahead (m) it turns by more than CORNER_ANGLE (rad), every obstacle slows the base (at
# full speed round the divider's end the base cut the corner to 0.35 m and was blocked: 40 s)
CORNER_AHEAD = 1.0
CORNER_ANGLE = 0.35
PROGRESS_WINDOW = 40  # points searched ahead for the nearest (2 m: no jumps across loops)
MIN_LOOKAHEAD = 0.25  # m: the look-ahead beside obstacles
ESCAPE_DIRECTIONS = 36  # directions tried by escape_motion
REAPPROACH_FACTOR = 2.0  # aligning, a pose estimate this many tolerances off drives back


@dataclass
class LocalPlannerSettings:
    max_linear: float = 0.6
    min_linear: float = 0.05
    max_reverse: float = 0.2
    max_angular: float = 1.0
    linear_acceleration: float = 1.0
    angular_acceleration: float = 2.0
    lookahead: float = 0.6
    slow_clearance: float = 0.6
    slow_wall_clearance: float = 0.2  # beside the map's walls alone: known before they are seen
    stop_margin: float = 0.1
    robot_radius: float = 0.275
    xy_tolerance: float = 0.05
    yaw_tolerance: float = math.radians(3.0)
    fine_approach_distance: float = 0.4
    fine_approach_gain: float = 1.0  # 1/s: the approach's speed per metre left

    @classmethod
    def from_config(cls, config: dict) -> LocalPlannerSettings:
        local = config["local_planner"]
        fields = {k: float(local[k]) for k in cls.__dataclass_fields__ if k in local}
        return cls(robot_radius=float(config["robot"]["radius"]), **fields)


@dataclass
class Command:
    linear: float
    angular: float
    state: str  # following, turning, approaching, reversing, aligning, arrived, blocked


def wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


class LocalPlanner:
    """One plan at a time; ``command`` is called at the control rate with the latest pose."""

    def __init__(self, settings: LocalPlannerSettings | None = None) -> None:
        self.settings = settings or LocalPlannerSettings()
        self.path = np.zeros((0, 2))
        self.goal_yaw = 0.0
        self._progress = 0
        self._last = (0.0, 0.0)
        self._at_position = False

    def set_plan(self, path: np.ndarray, goal_yaw: float) -> None:
        self.path = densify(np.asarray(path, float), PLAN_SPACING)
        self.goal_yaw = goal_yaw
        self._progress = 0
        self._at_position = False

    def remaining(self) -> float:
        """Length (m) of the plan from the robot's progress point to the goal."""
        ahead = self.path[self._progress :]
        return float(np.linalg.norm(np.diff(ahead, axis=0), axis=1).sum())

    def ahead(self, x: float, y: float) -> np.ndarray:
        """The rest of the plan from the robot's position (x, y) on."""
        return np.vstack([[x, y], self.path[self._progress :]])

    @property
    def velocity(self) -> tuple[float, float]:
        """The last command (v, w): where the acceleration limits ramp from."""
        return self._last

    def reset_velocity(self, velocity: tuple[float, float] = (0.0, 0.0)) -> None:
        """Ramp from ``velocity``: standing (a recovery), or the command a goal that this one
        replaced was driving at (no brake between them)."""
        self._last = velocity

    def command(
        self,
        pose: tuple[float, float, float],
        clearance: Callable[[np.ndarray, np.ndarray], np.ndarray],
        dt: float,
        unmapped: float | None = None,
    ) -> Command:
        """(v, w) for the next ``dt``; ``clearance(xs, ys)`` is the distance from points to the
        nearest obstacle (costmap and latest scan), ``unmapped`` the robot's distance to the
        nearest one that is not a wall of the map (None: every obstacle counts as unmapped)."""
        s = self.settings
        x, y, yaw = pose
        goal = self.path[-1]
        distance = math.hypot(goal[0] - x, goal[1] - y)
        if self._at_position and distance > REAPPROACH_FACTOR * s.xy_tolerance:
            self._at_position = False  # the estimate moved (a localization correction)
        if self._at_position or distance <= s.xy_tolerance:
            self._at_position = True
            error = wrap(self.goal_yaw - yaw)
            if abs(error) <= s.yaw_tolerance:
                return self._limited(0.0, 0.0, dt, "arrived", hard_stop=True)
            braking = 2.0 * ALIGN_BRAKING_SHARE * s.angular_acceleration * abs(error)
            w = math.copysign(max(MIN_ANGULAR, min(s.max_angular, math.sqrt(braking))), error)
            return self._limited(0.0, w, dt, "aligning")
        own = float(clearance(np.array([x]), np.array([y]))[0])
        free = own - s.robot_radius
        walls_only = unmapped is not None and not self._corner_ahead()
        if distance < s.fine_approach_distance:
            target, state = goal, "approaching"
        else:
            # Near obstacles look less far ahead: pure pursuit cuts a corner by a fraction of
            # its look-ahead, and the tucked arm stands out above the footprint. Beside the
            # map's walls on a straight plan there is no corner to cut, and a short look-ahead
            # at speed weaves (down the corridor into its wall: navigation_seed3).
            room = unmapped - s.robot_radius if walls_only else free
            lookahead = float(np.clip(room, MIN_LOOKAHEAD, s.lookahead))
            target, state = self._lookahead_point(x, y, lookahead), "following"
        heading = wrap(math.atan2(target[1] - y, target[0] - x) - yaw)
        near = distance < NEAR_GOAL
        reverse = near and abs(heading) > math.pi / 2
        if reverse:  # just passed: the rear's bearing steers, as the front's would
            heading, state = wrap(heading + math.pi), "reversing"
        if state == "following":
            turn_beyond = HEADING_TURN_IN_PLACE
        else:
            turn_beyond = NEAR_HEADING if near else APPROACH_HEADING
        if abs(heading) > turn_beyond:
            w = math.copysign(min(s.max_angular, YAW_GAIN * abs(heading)), heading)
            return self._limited(0.0, w, dt, "turning")
        top = s.max_reverse if reverse else s.max_linear
        speed = top * self._proximity_scale(free, unmapped if walls_only else None)
        speed = min(speed, self.braking_speed(distance))
        speed *= max(0.0, math.cos(heading))
        to_target = max(math.hypot(target[0] - x, target[1] - y), 1e-6)
        w = 2.0 * speed * math.sin(heading) / to_target
        if abs(w) > s.max_angular:
            speed *= s.max_angular / abs(w)
            w = math.copysign(s.max_angular, w)
        if reverse:
            speed = -speed
        # Near the goal only the stretch to it matters (a goal beside a wall stays reachable).
        horizon = distance if state != "following" else math.inf
        if not self._path_clear(x, y, yaw, speed, w, clearance, horizon):
            return self._limited(0.0, 0.0, dt, "blocked", hard_stop=True)
        return self._limited(speed, w, dt, state)

    def _proximity_scale(self, free: float, unmapped: float | None) -> float:
        """The share of the top speed allowed ``free`` metres beyond the footprint from the
        nearest obstacle: from ``slow_clearance`` down for what the sensors saw (every
        obstacle when ``unmapped`` is None), from ``slow_wall_clearance`` down beside the
        map's walls alone."""
        s = self.settings
        if unmapped is None:
            return float(np.clip(free / s.slow_clearance, 0.25, 1.0))
        sensed = (unmapped - s.robot_radius) / s.slow_clearance
        return float(np.clip(min(sensed, free / s.slow_wall_clearance), 0.25, 1.0))

    def _corner_ahead(self) -> bool:
        """Whether the plan turns by more than CORNER_ANGLE within CORNER_AHEAD of the
        robot's progress point, the turn to the goal's yaw at its end included (a waypoint's
        yaw is the way on: it is passed at speed)."""
        count = int(CORNER_AHEAD / PLAN_SPACING) + 1
        ahead = self.path[self._progress : self._progress + count]
        steps = np.diff(ahead, axis=0)
        steps = steps[np.linalg.norm(steps, axis=1) > 1e-9]
        if not len(steps):
            return False
        headings = np.arctan2(steps[:, 1], steps[:, 0])
        if self._progress + count >= len(self.path):
            headings = np.append(headings, self.goal_yaw)
        turned = np.abs((headings - headings[0] + math.pi) % (2 * math.pi) - math.pi)
        return bool(turned.max() > CORNER_ANGLE)

    def braking_speed(self, distance: float) -> float:
        """The fastest speed from which the base still stops ``distance`` from here: at
        constant deceleration, and near the goal at ``fine_approach_gain`` per metre left (an
        exponential approach, once that asks no more than the same deceleration)."""
        s = self.settings
        deceleration = BRAKING_SHARE * s.linear_acceleration
        near_speed = deceleration / s.fine_approach_gain  # where gain * v = the deceleration
        near = near_speed / s.fine_approach_gain
        if distance <= near:
            return max(s.min_linear, s.fine_approach_gain * distance)
        return math.sqrt(near_speed**2 + 2.0 * deceleration * (distance - near))

    def _lookahead_point(self, x: float, y: float, lookahead: float) -> np.ndarray:
        """The plan's point ``lookahead`` past its point nearest the robot (never going back
        along the plan)."""
        window = self.path[self._progress : self._progress + PROGRESS_WINDOW]
        self._progress += int(np.argmin(np.hypot(window[:, 0] - x, window[:, 1] - y)))
        ahead = self.path[self._progress :]
        along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(ahead, axis=0), axis=1))])
        index = int(np.searchsorted(along, lookahead))
        return ahead[min(index, len(ahead) - 1)]

    def _path_clear(self, x, y, yaw, v, w, clearance, horizon: float = math.inf) -> bool:
        """No obstacle within the footprint + margin along the next stretch of the arc (at
        most ``horizon`` long)."""
        s = self.settings
        length = min(max(abs(v) * CHECK_HORIZON_S, CHECK_MIN_DISTANCE), max(horizon, 1e-3))
        count = 6
        t = np.linspace(length / count, length, count) * (-1.0 if v < 0 else 1.0)
        if abs(w) < 1e-3 or abs(v) < 1e-6:
            xs, ys = x + t * math.cos(yaw), y + t * math.sin(yaw)
        else:
            radius = v / w
            angle = yaw + t / radius
            xs = x + radius * (np.sin(angle) - math.sin(yaw))
            ys = y - radius * (np.cos(angle) - math.cos(yaw))
        here = float(clearance(np.array([x]), np.array([y]))[0])
        ahead = clearance(xs, ys)
        limit = s.robot_radius + s.stop_margin
        # Moving away from a close obstacle is allowed: only points that get no closer count.
        return bool(np.all((ahead >= limit) | (ahead > here + 1e-3)))

    def _limited(self, v: float, w: float, dt: float, state: str, hard_stop=False) -> Command:
        s = self.settings
        if hard_stop:  # no ramp down: stop (or hold) at once
            self._last = (v, w)
            return Command(v, w, state)
        last_v, last_w = self._last
        dv, dw = s.linear_acceleration * dt, s.angular_acceleration * dt
        v = float(np.clip(v, last_v - dv, last_v + dv))
        w = float(np.clip(w, last_w - dw, last_w + dw))
        self._last = (v, w)
        return Command(v, w, state)


def recovery_kind(attempt: int, blocked: bool) -> str:
    """What move_base's recovery ``attempt`` (from 1) does: "replan", then "rotate" in place
    (to look round, as move_base's rotate_recovery), then "move away" from the nearest
    obstacle. Blocked by an obstacle ahead the robot moves away from attempt 2: a turn on the
    spot beside it saw nothing new (bench seed 9, twice: 7 s, then it moved away)."""
    if attempt == 1:
        return "replan"
    return "rotate" if attempt == 2 and not blocked else "move away"


def escape_motion(
    pose: tuple[float, float, float],
    clearance: Callable[[np.ndarray, np.ndarray], np.ndarray],
    step: float,
) -> tuple[float, float] | None:
    """A recovery's way out from beside an obstacle: (turn in place, then drive this signed
    distance) towards the point ``step`` away where the clearance grows most, turning the
    least (the base may back out). None when no direction gains clearance. Straight back, the
    old recovery, drove the base into a table beside it as often as away from it."""
    x, y, yaw = pose
    angles = np.linspace(-math.pi, math.pi, ESCAPE_DIRECTIONS, endpoint=False)
    gains = clearance(x + step * np.cos(angles), y + step * np.sin(angles))
    gains = gains - float(clearance(np.array([x]), np.array([y]))[0])
    best = int(np.argmax(gains))
    if gains[best] <= 1e-3:
        return None
    forward, backward = wrap(angles[best] - yaw), wrap(angles[best] + math.pi - yaw)
    return (forward, step) if abs(forward) <= abs(backward) else (backward, -step)
