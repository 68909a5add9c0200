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


@pytest.mark.ros
def test_sigint_shuts_everything_down_cleanly(tmp_path):
    import os
    import signal
    import time

    from conftest import free_port

    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://localhost:{port}", ROS_HOME=str(tmp_path))
    launch = subprocess.Popen(
        ["roslaunch", "-p", str(port), "tiago_routine", "sim.launch"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    # Wait for the first camera frame: the render process is then up too.
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline:
        echo = subprocess.run(
            ["rostopic", "echo", "-n", "1", "/xtion/rgb/camera_info/header"],
            env=env,
            capture_output=True,
            timeout=60,
            check=False,
        )
        if echo.returncode == 0:
            break
        time.sleep(0.5)
    else:
        launch.kill()
        pytest.fail("no camera frame within 60 s")
    bridge = subprocess.run(
        ["pgrep", "-f", f"__log:={tmp_path}.*sim_bridge"],
        capture_output=True,
        text=True,
        check=False,
    ).stdout.split()
    assert bridge, "the bridge process was not found"
    launch.send_signal(signal.SIGINT)
    output, _ = launch.communicate(timeout=30)
    assert launch.returncode == 0, output[-3000:]
    # roslaunch escalates to SIGTERM after 15 s: a node that needed it did not exit on SIGINT
    assert "escalating to SIGTERM" not in output, output[-3000:]
    assert "Traceback" not in output, output[-3000:]
    for pid in bridge:
        assert not os.path.exists(f"/proc/{pid}"), "the bridge outlived roslaunch"
