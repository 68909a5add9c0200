"""The rules that end or rescue a drive to a goal (move_base's planner_patience,
controller_patience and oscillation timeout, its recovery sequence, and the arrival check):
when the goal has taken too long, when the robot is blocked or makes no progress, when the
plan is due for a refresh, when replans keep finding the goal in collision, and when an
arrival is confirmed. Pure: it takes sim times (s) and distances and returns decisions; the
node (nodes/move_base_node.py) does what they say. No ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum


@dataclass(frozen=True)
class DriveSettings:
    goal_timeout: float  # s: the goal is aborted after this
    stuck_time: float  # s blocked by an obstacle ahead before a recovery
    stall_factor: float  # a recovery after this many stuck_times without progress
    progress_distance: float  # m along the plan that count as progress
    max_recoveries: int  # then the goal is aborted
    replan_period: float  # s between the plan's refreshes
    fine_approach_distance: float  # m: no refresh this near the goal (it is driven straight)
    collision_replans: int  # refreshes in a row finding the goal in collision abort it
    max_control_period: float  # s: the local planner's ramp spans at most this
    arrival_slack: float  # tolerances times this still count after the settling
    xy_tolerance: float
    yaw_tolerance: float

    @classmethod
    def from_config(cls, config: dict) -> DriveSettings:
        recovery, local = config["recovery"], config["local_planner"]
        return cls(
            goal_timeout=float(recovery["goal_timeout"]),
            stuck_time=float(recovery["stuck_time"]),
            stall_factor=float(recovery["stall_factor"]),
            progress_distance=float(recovery["progress_distance"]),
            max_recoveries=int(recovery["max_recoveries"]),
            replan_period=float(config["global_planner"]["replan_period"]),
            fine_approach_distance=float(local["fine_approach_distance"]),
            collision_replans=int(recovery["collision_replans"]),
            max_control_period=float(local["max_control_period"]),
            arrival_slack=float(local["arrival_slack"]),
            xy_tolerance=float(local["xy_tolerance"]),
            yaw_tolerance=float(local["yaw_tolerance"]),
        )


class Arrival(Enum):
    NOT_YET = "not yet"
    SETTLE = "settle"  # stand still and look again: under load the pose lags the robot
    ARRIVED = "arrived"


class DriveSupervisor:
    """One goal's drive, from ``started`` (sim s)."""

    def __init__(self, settings: DriveSettings, started: float) -> None:
        self.settings = settings
        self.started = started
        self.recoveries = 0
        self.state = ""  # the local planner's last command state
        self.state_time: dict[str, float] = {}  # sim s in each state (for the log)
        self._best = (math.inf, started)  # least distance left along the plan, and when
        self._blocked_since: float | None = None
        self._last_plan = started
        self._last_command = started
        self._in_collision = 0
        self._settled = False

    def timed_out(self, now: float) -> str | None:
        """The reason to abort when the goal has taken longer than ``goal_timeout``."""
        if now - self.started > self.settings.goal_timeout:
            return f"goal not reached within {self.settings.goal_timeout} s"
        return None

    def progress(self, now: float, remaining: float) -> None:
        """The distance left along the plan (detours count; turning and aligning make none,
        so only a long wait without progress counts)."""
        if remaining < self._best[0] - self.settings.progress_distance:
            self._best = (remaining, now)

    def newly_blocked(self, now: float) -> bool:
        """True at the first step of a block by an obstacle ahead (then the goal is checked
        for a collision: no wait or recovery can reach a goal in one)."""
        if self.state != "blocked":
            self._blocked_since = None
            return False
        if self._blocked_since is None:
            self._blocked_since = now
            return True
        return False

    def recovery_due(self, now: float) -> tuple[str, bool] | None:
        """(why, blocked) when a recovery is due: blocked for ``stuck_time``, or no progress
        for ``stall_factor`` times that."""
        stuck = self.settings.stuck_time
        blocked = self._blocked_since is not None and now - self._blocked_since > stuck
        if blocked:
            return "blocked", True
        if now - self._best[1] > self.settings.stall_factor * stuck:
            return f"no progress ({self.state})", False
        return None

    def start_recovery(self, distance: float) -> str | None:
        """Count a recovery; the reason to abort when they are used up."""
        self.recoveries += 1
        if self.recoveries > self.settings.max_recoveries:
            return (
                f"no progress after {self.recoveries - 1} recoveries "
                f"({distance:.2f} m from the goal)"
            )
        return None

    def recovered(self, now: float) -> None:
        """After a recovery's new plan: progress, blocks and the refresh count from now."""
        self._best = (math.inf, now)
        self._last_plan = now
        self._blocked_since, self.state = None, ""

    def replan_due(self, now: float, distance: float) -> bool:
        s = self.settings
        return now - self._last_plan > s.replan_period and distance > s.fine_approach_distance

    def replanned(self, now: float, remaining: float | None) -> None:
        """A refresh that planned; ``remaining`` along the new plan when it replaced the old
        (one round the far side of an obstacle first seen now is longer, and that is no
        stall)."""
        self._in_collision = 0
        if remaining is not None:
            self._best = (remaining, now)
        self._last_plan = now

    def replan_failed(self, now: float, goal_in_collision: bool) -> bool:
        """A refresh that found no plan; True when the goal has been in collision on
        ``collision_replans`` refreshes in a row (abort: it would have been refused at the
        start)."""
        self._in_collision = self._in_collision + 1 if goal_in_collision else 0
        self._last_plan = now
        return self._in_collision >= self.settings.collision_replans

    @property
    def collisions_in_a_row(self) -> int:
        return self._in_collision

    def command_period(self, now: float) -> float:
        """The sim s the local planner's next command ramps over: since the last one, at most
        ``max_control_period`` (a late loop must not brake at one nominal period's ramp, and
        several commands at one instant must not each ramp a period)."""
        dt = min(max(0.0, now - self._last_command), self.settings.max_control_period)
        self._last_command = now
        return dt

    def commanded(self, state: str, dt: float) -> None:
        """The local planner's command state, held for ``dt`` sim s."""
        self.state_time[self.state] = self.state_time.get(self.state, 0.0) + dt
        self.state = state

    def arrival(self, state: str, distance: float, yaw_error: float) -> Arrival:
        """An arrival is confirmed after the robot has settled: the local planner says
        "arrived", the node stands the robot still, and the next look (within the slack of
        the tolerances: what the pose moved while it settled is its lag) confirms it."""
        s = self.settings
        within_slack = (
            distance <= s.arrival_slack * s.xy_tolerance
            and yaw_error <= s.arrival_slack * s.yaw_tolerance
        )
        arrived = state == "arrived" or (self._settled and within_slack)
        if arrived and not self._settled:
            self._settled = True
            return Arrival.SETTLE
        self._settled = arrived
        return Arrival.ARRIVED if arrived else Arrival.NOT_YET

    def times(self) -> str:
        """The sim s spent in each command state, for the log."""
        return ", ".join(f"{state or 'start'} {s:.1f}" for state, s in self.state_time.items())
