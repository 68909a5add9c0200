"""move_base's rules for a drive: time-out, blocks and stalls, recoveries, plan refreshes,
goals in collision, and the settled arrival."""

import pytest

from tiago_routine.operations.drive_supervisor import Arrival, DriveSettings, DriveSupervisor
from tiago_routine.util.navigation_config import load_navigation_config

SETTINGS = DriveSettings.from_config(load_navigation_config())


def supervisor(**changes) -> DriveSupervisor:
    settings = DriveSettings(**{**SETTINGS.__dict__, **changes})
    return DriveSupervisor(settings, started=100.0)


def test_the_settings_come_from_the_navigation_yaml():
    assert SETTINGS.stuck_time == 4.0 and SETTINGS.max_recoveries == 4
    assert SETTINGS.replan_period == 2.0 and SETTINGS.collision_replans == 2


def test_a_goal_times_out():
    drive = supervisor(goal_timeout=30.0)
    assert drive.timed_out(129.0) is None
    assert drive.timed_out(131.0) == "goal not reached within 30.0 s"


def test_blocked_for_stuck_time_starts_a_recovery_and_they_run_out():
    drive = supervisor(stuck_time=4.0, max_recoveries=2)
    drive.progress(100.0, 5.0)
    drive.commanded("blocked", 0.05)
    assert drive.newly_blocked(101.0) and not drive.newly_blocked(102.0)
    assert drive.recovery_due(104.9) is None
    assert drive.recovery_due(105.1) == ("blocked", True)
    assert drive.start_recovery(3.0) is None
    drive.recovered(106.0)
    assert drive.state == "" and drive.recovery_due(107.0) is None
    assert drive.start_recovery(3.0) is None
    assert drive.start_recovery(3.0) == "no progress after 2 recoveries (3.00 m from the goal)"


def test_no_progress_for_stall_factor_stuck_times_starts_a_recovery():
    drive = supervisor(stuck_time=4.0, stall_factor=3, progress_distance=0.1)
    drive.progress(100.0, 5.0)
    drive.commanded("align", 0.05)  # turning on the spot makes no progress along the plan
    drive.progress(110.0, 4.95)  # less than progress_distance: not progress
    assert drive.recovery_due(111.9) is None
    assert drive.recovery_due(112.1) == ("no progress (align)", False)
    drive.progress(112.1, 4.8)
    assert drive.recovery_due(113.0) is None


def test_the_plan_is_refreshed_each_period_but_not_in_the_fine_approach():
    drive = supervisor(replan_period=2.0, fine_approach_distance=0.4)
    assert not drive.replan_due(101.9, 3.0)
    assert drive.replan_due(102.1, 3.0) and not drive.replan_due(102.1, 0.3)
    drive.replanned(102.1, remaining=6.0)  # a longer way round something new: no stall
    assert drive.recovery_due(102.1 + 3 * SETTINGS.stuck_time - 0.1) is None
    assert not drive.replan_due(103.0, 3.0)


def test_refreshes_that_find_the_goal_in_collision_in_a_row_abort():
    drive = supervisor(collision_replans=2)
    assert not drive.replan_failed(102.0, goal_in_collision=True)
    assert not drive.replan_failed(104.0, goal_in_collision=False)  # the row is broken
    assert not drive.replan_failed(106.0, goal_in_collision=True)
    assert drive.replan_failed(108.0, goal_in_collision=True)
    assert drive.collisions_in_a_row == 2


def test_the_command_period_is_capped_and_never_negative():
    drive = supervisor(max_control_period=0.25)
    assert drive.command_period(100.05) == pytest.approx(0.05)
    assert drive.command_period(101.0) == 0.25  # a late loop ramps one capped period
    assert drive.command_period(101.0) == 0.0  # a second command at the same instant


def test_an_arrival_is_confirmed_after_settling_within_the_slack():
    drive = supervisor(xy_tolerance=0.02, yaw_tolerance=0.0175, arrival_slack=1.5)
    assert drive.arrival("approach", 0.5, 0.0) is Arrival.NOT_YET
    assert drive.arrival("arrived", 0.015, 0.01) is Arrival.SETTLE
    assert drive.arrival("align", 0.028, 0.02) is Arrival.ARRIVED  # lag within the slack
    drive = supervisor(xy_tolerance=0.02, yaw_tolerance=0.0175, arrival_slack=1.5)
    assert drive.arrival("arrived", 0.015, 0.01) is Arrival.SETTLE
    assert drive.arrival("align", 0.035, 0.0) is Arrival.NOT_YET  # it moved: drive on
    assert drive.arrival("arrived", 0.01, 0.0) is Arrival.SETTLE  # and settle again


def test_the_time_in_each_state_is_logged():
    drive = supervisor()
    drive.commanded("approach", 0.0)
    drive.commanded("align", 2.0)
    drive.commanded("arrived", 1.5)
    assert drive.times() == "start 0.0, approach 2.0, align 1.5"
