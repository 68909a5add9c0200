"""Client calls that outlive their server: a node killed mid-request and respawned by its
launch must cost the caller one failed step, never a hang. Node A's proxies (and the fault
tests, which kill the servers) go through these."""

from __future__ import annotations

import time
from collections.abc import Callable

import actionlib
import rospy
from actionlib.action_client import CommState
from actionlib_msgs.msg import GoalStatus

from tiago_routine.errors import SimRestartedError
from tiago_routine.util.calls import CallTimeoutError, call_with_timeout

SERVER_LOST_S = 2.0  # wall s without the action server's status publisher: it died
SERVER_LOST = "action server went away mid-goal"  # the reason run_goal gives for it
POLL_S = 0.5  # s between checks while a goal runs (sim s; wall s if sim time stops)
WALL_SLACK = 3.0  # a sim-time bound is also this many times as many wall s (sim time may stop)
# wall s between looks at a goal's state when no notification comes (actionlib notifies the
# end of the goal it tracks, not the one whose transition it dropped: see goal_done): a tenth
# of the wait within these bounds, so that a short wait in a caller's loop keeps its period
RESULT_LOOK_MIN_S = 0.005
RESULT_LOOK_MAX_S = 0.05
UNTIL_POLL_S = 0.05  # s between looks at a goal's ``until`` condition
PASSING = "passing"  # run_goal's text for a goal left running once ``until`` held


class SimpleActionClient(actionlib.SimpleActionClient):
    """actionlib's, with the transitions and feedback of a goal handle it does not track
    logged at debug level instead of as errors. Both come whenever a goal replaces another
    (the previous goal's last transitions) and when a server answers before ``send_goal``
    has stored the handle (``goal_done`` reads that goal's end from the handle itself): an
    error in the log of every run that went well is noise a user learns to ignore."""

    def _handle_transition(self, gh) -> None:
        if gh != self.gh:
            rospy.logdebug("%s: a transition of a goal no longer tracked", self.action_client.ns)
            return
        super()._handle_transition(gh)

    def _handle_feedback(self, gh, feedback) -> None:
        if gh != self.gh:
            return  # another goal's (actionlib drops it too, after logging an error)
        super()._handle_feedback(gh, feedback)


def goal_done(client) -> bool:
    """Whether ``client``'s (a SimpleActionClient) current goal has ended, from its goal
    handle alone. SimpleActionClient's own state is wrong both ways on a loaded machine:
    when the result comes before ``send_goal`` has stored the handle it drops the transition
    ("Got a transition callback on a goal handle that we're not tracking") and never becomes
    DONE; and the previous goal's DONE callback, still running when the next ``send_goal``
    begins, sets the new goal's state to DONE before the server has seen it."""
    handle = client.gh
    return handle is not None and handle.get_comm_state() == CommState.DONE


def wait_for_result(client, timeout: float) -> bool:
    """True once ``client``'s goal is done (``goal_done``), False after ``timeout`` sim s (or
    WALL_SLACK times that in wall s, when sim time stops). Raises SimRestartedError when sim
    time moves back: actionlib's own wait then loops until the result, however long. Sleeps
    on the client's ``done_condition`` (a goal's end wakes it at once), never under its lock
    while reading the goal's state: actionlib takes the two locks the other way round."""
    start = rospy.Time.now()
    wall_end = time.monotonic() + WALL_SLACK * timeout + 1.0
    look = min(max(timeout / 10.0, RESULT_LOOK_MIN_S), RESULT_LOOK_MAX_S)
    while not goal_done(client):
        now = rospy.Time.now()
        if now < start:
            raise SimRestartedError(
                f"sim time moved back {(start - now).to_sec():.1f} s: the simulator restarted"
            )
        if (now - start).to_sec() >= timeout or time.monotonic() > wall_end:
            return False
        if rospy.is_shutdown():
            return False
        with client.done_condition:
            client.done_condition.wait(look)
    return True


def wait_for_action_server(client, timeout: float) -> bool:
    """``client.wait_for_server`` bounded in wall s: its own bound is sim time, which at a
    high real-time factor runs out before a starting server has connected."""
    deadline = time.monotonic() + timeout
    while not client.wait_for_server(rospy.Duration(POLL_S)):
        if time.monotonic() > deadline or rospy.is_shutdown():
            return False
    return True


def run_goal(
    client,
    goal,
    timeout: float,
    server_timeout: float,
    until: Callable[[], bool] | None = None,
) -> tuple[int, str]:
    """Send ``goal`` through ``client`` (a SimpleActionClient) and wait for its end: the
    final state and status text. Waits first for the server (a respawned one comes back);
    the wait for the result is wall-bounded (sim time can stop) and cancels on time-out; a
    server that goes away mid-goal (its status topic loses its publisher) ends the goal at
    once instead of after ``timeout``. With ``until``, returns (ACTIVE, PASSING) as soon as
    it holds, the goal left running (a waypoint passed: the next goal replaces it)."""
    name = client.action_client.ns
    if not wait_for_action_server(client, server_timeout):
        return GoalStatus.ABORTED, f"no {name} action server within {server_timeout:.0f} s"
    client.send_goal(goal)
    return wait_goal(client, timeout, until)


def wait_goal(client, timeout: float, until: Callable[[], bool] | None = None) -> tuple[int, str]:
    """``run_goal``'s wait for the goal ``client`` sent last (one left running, say)."""
    name = client.action_client.ns
    deadline = time.monotonic() + timeout
    lost_since = None
    try:
        while not wait_for_result(client, POLL_S if until is None else UNTIL_POLL_S):
            if until is not None and until():
                return GoalStatus.ACTIVE, PASSING
            if rospy.is_shutdown():
                client.cancel_goal()
                return GoalStatus.ABORTED, "shutting down"
            if time.monotonic() > deadline:
                client.cancel_goal()
                return GoalStatus.ABORTED, f"no result within {timeout:.0f} s (wall)"
            if client.action_client.status_sub.get_num_connections() == 0:
                lost_since = lost_since or time.monotonic()
                if time.monotonic() - lost_since > SERVER_LOST_S:
                    client.stop_tracking_goal()
                    return GoalStatus.ABORTED, f"the {name} {SERVER_LOST}"
            else:
                lost_since = None
    except SimRestartedError as error:
        client.cancel_goal()
        return GoalStatus.ABORTED, str(error)
    return client.get_state(), client.get_goal_status_text()


class ServiceLostError(RuntimeError):
    """The service was not there, died mid-call, or did not answer in time."""


def call_service(
    name: str, kind, request: dict, timeout: float, server_timeout: float, attempts: int = 2
):
    """``name``'s answer to ``request`` (the request's fields). Waits (bounded) for the
    service before each attempt, so a respawned server is found again; a call the server
    dropped (it died) is made again, up to ``attempts`` in all; each answer is bounded by
    ``timeout`` wall s (rospy's calls have none). Only for requests that may be repeated."""
    proxy = rospy.ServiceProxy(name, kind)
    reasons = []
    for _ in range(attempts):
        try:
            rospy.wait_for_service(name, timeout=server_timeout)
        except rospy.ROSException:
            reasons.append(f"no {name} service within {server_timeout:.0f} s")
            continue
        try:
            return call_with_timeout(proxy, timeout, **request)
        except CallTimeoutError as error:
            raise ServiceLostError(f"{name}: {error}") from error
        except rospy.ServiceException as error:
            reasons.append(f"{name} failed: {error}")
            rospy.logwarn("%s; calling again", reasons[-1])
    raise ServiceLostError("; ".join(reasons))
