"""The human node refuses a malformed ~order at start with a clear error (real roscore)."""

import subprocess

import pytest


@pytest.mark.ros
@pytest.mark.parametrize(
    ("order", "message"),
    [("1,1,2", "not a permutation"), ("1,2", "not a permutation"), ("a,b,c", "integer ids")],
)
def test_malformed_order_stops_the_node(ros_env, order, message):
    proc = subprocess.run(
        ["rosrun", "tiago_routine", "human_node", f"_order:={order}"],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=30,
        check=False,
    )
    assert proc.returncode != 0
    assert message in proc.stderr + proc.stdout


@pytest.mark.ros
def test_malformed_seed_stops_the_node(ros_env):
    proc = subprocess.run(
        ["rosrun", "tiago_routine", "human_node", "_seed:=abc"],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=30,
        check=False,
    )
    assert proc.returncode != 0
    assert "seed" in proc.stderr + proc.stdout
