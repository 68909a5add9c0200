"""The bridge refuses to start without /use_sim_time, or with a bad scenario (real roscore)."""

import subprocess

import pytest


def _run_bridge(env, *args):
    return subprocess.run(
        ["rosrun", "tiago_routine", "sim_bridge", *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


@pytest.mark.ros
def test_refuses_to_start_without_sim_time(ros_env):
    proc = _run_bridge(ros_env)
    assert proc.returncode != 0
    assert "/use_sim_time is not true" in proc.stdout + proc.stderr


@pytest.mark.ros
def test_a_bad_scenario_stops_it_with_the_reason(ros_env):
    subprocess.run(
        ["rosparam", "set", "/use_sim_time", "true"], env=ros_env, check=True, timeout=30
    )
    proc = _run_bridge(ros_env, "_scenario:=nowhere")
    assert proc.returncode != 0
    assert "known scenarios" in proc.stdout + proc.stderr
