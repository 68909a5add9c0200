"""Shared pytest fixtures: a real roscore on a free port for tests that need a master."""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MASTER_START_TIMEOUT_S = 60.0  # wall s: a hang guard (a loaded machine starts slowly)


def pytest_sessionstart(session: pytest.Session) -> None:
    """Fail fast, with the fix, when pytest runs outside the project's environment."""
    try:
        import rospy  # noqa: F401

        import tiago_routine.msg  # noqa: F401
    except ImportError as error:
        pytest.exit(
            f"cannot import ROS or the generated messages ({error}); "
            "run 'make test', or 'source tools/env.sh' first",
            returncode=3,
        )


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.fixture
def ros_env(tmp_path: Path) -> Iterator[dict[str, str]]:
    """Start a roscore on a free loopback port; yield the environment that talks to it."""
    import rosgraph

    port = free_port()
    env = dict(os.environ)
    env.update(
        ROS_MASTER_URI=f"http://localhost:{port}",
        ROS_HOSTNAME="localhost",
        ROS_HOME=str(tmp_path / "ros_home"),
        ROS_LOG_DIR=str(tmp_path / "ros_log"),
    )
    core = subprocess.Popen(
        [shutil.which("roscore") or "roscore", "-p", str(port)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + MASTER_START_TIMEOUT_S
    master = rosgraph.Master("/pytest", master_uri=env["ROS_MASTER_URI"])
    while not master.is_online():
        if time.monotonic() > deadline or core.poll() is not None:
            core.kill()
            pytest.fail(f"roscore did not come up on port {port}")
        time.sleep(0.1)
    try:
        yield env
    finally:
        core.terminate()
        try:
            core.wait(timeout=10)
        except subprocess.TimeoutExpired:
            core.kill()


def pytest_terminal_summary(terminalreporter) -> None:
    """One line a rostest (test_rostests' ``rostest`` property): cases, outcome, time."""
    lines = [
        value
        for reports in terminalreporter.stats.values()
        for report in reports
        if getattr(report, "when", None) == "call"
        for key, value in getattr(report, "user_properties", ())
        if key == "rostest"
    ]
    if lines:
        terminalreporter.section("rostests")
        for line in lines:
            terminalreporter.write_line(line)


@cache
def launch_time_limit(launch_file: Path) -> float:
    """The largest ``time-limit`` of a .test file's test nodes, through its includes: how long
    its author expects it may take."""
    root = ET.parse(launch_file).getroot()
    limits = [float(t.get("time-limit", 60)) for t in root.iter("test")]
    for include in root.iter("include"):
        found = re.fullmatch(r"\$\(find tiago_routine\)/(.+)", include.get("file", ""))
        if found:
            limits.append(launch_time_limit(ROOT / found.group(1)))
    return max(limits, default=0.0)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The rostests first, the longest first, then everything else in its order: with
    ``-n 2`` (make test) each worker takes the next test as it finishes one, so the long ones
    do not end up together at the end."""

    def cost(item: pytest.Item) -> float:
        if item.get_closest_marker("ros") is None or not hasattr(item, "callspec"):
            return 0.0
        launch_file = item.callspec.params.get("launch_file")
        return launch_time_limit(launch_file) if isinstance(launch_file, Path) else 0.0

    items.sort(key=cost, reverse=True)
