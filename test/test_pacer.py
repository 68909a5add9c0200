"""The bridge's pacing of sim time against wall time."""

import pytest

from sim_bridge.pacer import Pacer


def test_the_pace_holds_sim_time_to_the_target_factor():
    pacer = Pacer(2.0, sim=10.0, wall=100.0)
    assert pacer.delay(sim=11.0, wall=100.2) == pytest.approx(0.3)  # 1 s sim is 0.5 s wall
    assert pacer.delay(sim=11.0, wall=100.6) == 0.0  # behind: no sleep, no burst either


def test_fallen_far_behind_the_pace_restarts_instead_of_catching_up():
    pacer = Pacer(1.0, sim=0.0, wall=0.0)
    assert pacer.delay(sim=1.0, wall=2.0) == 0.0  # 1 s behind: restarts here
    assert pacer.delay(sim=1.5, wall=2.1) == pytest.approx(0.4)  # not 0 from the old origin


def test_a_pause_is_not_caught_up_and_zero_runs_free():
    pacer = Pacer(1.0, sim=0.0, wall=0.0)
    pacer.restart(sim=0.0, wall=30.0)  # paused for 30 s
    assert pacer.delay(sim=0.1, wall=30.0) == pytest.approx(0.1)
    assert Pacer(0.0, sim=0.0, wall=0.0).delay(sim=100.0, wall=0.0) == 0.0


def test_the_measured_factor_is_each_windows_own():
    pacer = Pacer(0.0, sim=0.0, wall=0.0)
    assert not pacer.measure(sim=3.0, wall=0.5)
    assert pacer.measure(sim=5.0, wall=1.0) and pacer.measured == pytest.approx(5.0)
    assert pacer.measure(sim=7.0, wall=2.0) and pacer.measured == pytest.approx(2.0)
