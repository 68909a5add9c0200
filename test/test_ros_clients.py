"""The client waits of util/ros_clients against actionlib's own client classes (no master)."""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import pytest
import rospy
from actionlib import SimpleActionClient, SimpleGoalState
from actionlib.action_client import CommState, GoalManager
from actionlib_msgs.msg import GoalStatus

from tiago_routine.adapters import ros_clients
from tiago_routine.adapters.ros_clients import PASSING, goal_done, wait_for_result, wait_goal
from tiago_routine.msg import NavigationAction, NavigationActionResult, NavigationGoal


class InstantServer:
    """Stands in for actionlib's ActionClient (its real GoalManager) with a server that
    refuses each goal before ``send_goal`` has returned: the race a loaded machine makes
    when a server answers within a millisecond (the fuzz's /navigation -> /move_base)."""

    def __init__(self, answers: bool = True) -> None:
        self.manager = GoalManager(NavigationAction)
        self.manager.register_send_goal_fn(self._refuse if answers else lambda _goal: None)
        self.manager.register_cancel_fn(lambda _goal_id: None)
        self.ns = "/instant"

    def send_goal(self, goal, transition_cb=None, feedback_cb=None):
        return self.manager.init_goal(goal, transition_cb, feedback_cb)

    def _refuse(self, action_goal) -> None:
        result = NavigationActionResult()
        result.status.goal_id = action_goal.goal_id
        result.status.status = GoalStatus.ABORTED
        result.status.text = "refused at once"
        self.manager.update_results(result)


@pytest.fixture
def sim_clock():
    """rospy's clock set without a master (restored afterwards)."""
    was = rospy.rostime.is_rostime_initialized()
    rospy.rostime.set_rostime_initialized(True)
    rospy.rostime._set_rostime(rospy.Time(100))
    yield
    rospy.rostime.set_rostime_initialized(was)


def instant_client(answers: bool = True, kind: type = SimpleActionClient) -> SimpleActionClient:
    client = kind.__new__(kind)  # no topics: no master needed
    client.action_client = InstantServer(answers)
    client.simple_state, client.gh = SimpleGoalState.DONE, None
    client.done_condition = threading.Condition()
    return client


def test_a_result_before_send_goal_returns_still_ends_the_wait(sim_clock):
    client = instant_client()
    client.send_goal(NavigationGoal())
    # actionlib dropped the transition: its own wait would block until its timeout
    assert client.simple_state != SimpleGoalState.DONE
    assert goal_done(client)
    assert wait_for_result(client, 1.0)
    assert client.get_state() == GoalStatus.ABORTED
    assert client.get_goal_status_text() == "refused at once"


def test_a_transition_of_an_untracked_goal_is_no_error_in_the_log(sim_clock, monkeypatch):
    errors = []
    monkeypatch.setattr(rospy, "logerr", lambda *args: errors.append(args))
    instant_client().send_goal(NavigationGoal())
    assert errors, "actionlib's own client logs the dropped transition as an error"
    errors.clear()
    client = instant_client(kind=ros_clients.SimpleActionClient)
    client.send_goal(NavigationGoal())
    assert errors == []
    assert wait_for_result(client, 1.0)
    assert client.get_goal_status_text() == "refused at once"


def test_no_goal_is_not_done(sim_clock):
    client = instant_client()
    client.simple_state = SimpleGoalState.PENDING
    assert not goal_done(client)


def test_the_previous_goals_late_done_callback_does_not_end_the_next_goal(sim_clock):
    """The race that failed the fuzz's controller goal 89 in CI (state PENDING, no text,
    0.02 s): goal 88's DONE callback had passed actionlib's "is this my handle" check and set
    the simple state DONE just after ``send_goal`` of goal 89 had set it PENDING."""
    client = instant_client(answers=False)
    client.send_goal(NavigationGoal())
    client.simple_state = SimpleGoalState.DONE  # what the late callback of the last goal did
    assert not goal_done(client)
    assert not wait_for_result(client, 0.05)


def test_a_goal_waited_for_until_a_condition_is_left_running_once_it_holds(sim_clock):
    """Node A's waypoints: the wait ends on the condition, the goal not cancelled (the next
    goal replaces it); without the condition the same wait runs to its time-out."""
    client = instant_client(answers=False)
    client.action_client.status_sub = FakeStatus()
    client.send_goal(NavigationGoal())
    looks = []
    state, text = wait_goal(client, 5.0, until=lambda: looks.append(1) or len(looks) >= 2)
    assert (state, text) == (GoalStatus.ACTIVE, PASSING)
    assert not goal_done(client) and client.gh.get_comm_state() != CommState.DONE
    assert len(looks) == 2


class EndingHandle:
    """A goal handle that another thread ends: counts the looks at its state."""

    def __init__(self) -> None:
        self.state, self.looks = CommState.ACTIVE, 0

    def get_comm_state(self):
        self.looks += 1
        return self.state


def ending_client(after: float) -> SimpleNamespace:
    """A client whose goal another thread ends ``after`` wall s, notifying as actionlib's
    transition callback does."""
    client = SimpleNamespace(gh=EndingHandle(), done_condition=threading.Condition())

    def end() -> None:
        time.sleep(after)
        with client.done_condition:
            client.gh.state = CommState.DONE
            client.done_condition.notify_all()

    threading.Thread(target=end, daemon=True).start()
    return client


def test_a_goals_end_wakes_the_wait_at_once(sim_clock, monkeypatch):
    monkeypatch.setattr(ros_clients, "RESULT_LOOK_MIN_S", 5.0)  # a look every 5 s
    monkeypatch.setattr(ros_clients, "RESULT_LOOK_MAX_S", 5.0)
    began = time.monotonic()
    assert wait_for_result(ending_client(0.2), 100.0)
    assert time.monotonic() - began < 2.5  # woken by the end, not by the next look


def test_the_wait_looks_at_the_goal_seldom(sim_clock):
    client = ending_client(0.3)
    assert wait_for_result(client, 10.0)
    assert client.gh.looks <= 10  # a look every 0.05 s, not every 5 ms


class FakeStatus:
    """The status subscriber's connection count: the server is there."""

    @staticmethod
    def get_num_connections() -> int:
        return 1
