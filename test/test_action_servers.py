"""The action servers' status publishing in wall time (adapters/action_servers.py), without a
master: actionlib's ActionServer as far as the helper sees it (its status timer, frequency and
publish callback). It publishes at its frequency with sim time stopped, and stops when shut
down as actionlib's ``stop`` shuts its timer down."""

import threading
import time
from types import SimpleNamespace

from tiago_routine.adapters.action_servers import publish_status_in_wall_time


class _Server:
    def __init__(self, frequency: float) -> None:
        self.count = 0
        self.lock = threading.Lock()
        self.sim_timer_stopped = threading.Event()
        self.action_server = SimpleNamespace(
            ns="/wall_status",
            status_frequency=frequency,
            status_timer=SimpleNamespace(shutdown=self.sim_timer_stopped.set),
            publish_status_async=self.publish_status_async,
        )

    def publish_status_async(self, event) -> None:
        assert event is None
        with self.lock:
            self.count += 1


def test_the_status_goes_out_in_wall_time_and_stops_with_its_timer():
    server = _Server(frequency=50.0)
    publish_status_in_wall_time(server)
    assert server.sim_timer_stopped.is_set(), "actionlib's sim-time timer must be shut down"
    time.sleep(0.5)  # sim time stands still (no /clock): a sim-time timer would not fire
    published = server.count
    assert 15 <= published <= 35, f"{published} status messages in 0.5 s at 50 Hz"
    server.action_server.status_timer.shutdown()
    time.sleep(0.1)
    settled = server.count
    time.sleep(0.2)
    assert server.count == settled, "the status went on after its timer was shut down"


def test_a_server_with_status_publishing_off_gets_no_timer():
    server = _Server(frequency=5.0)
    server.action_server.status_timer = None
    publish_status_in_wall_time(server)
    assert server.action_server.status_timer is None
