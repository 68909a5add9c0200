"""Shared by the ROS benchmarks: roslaunch on a private master port, and a rospy node on it."""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import time
from collections.abc import Iterator


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@contextlib.contextmanager
def launched(*launch_args: str, startup: float = 3.0) -> Iterator[subprocess.Popen]:
    """``roslaunch <launch_args>`` (a package and a file, or launch file paths) with its own
    roscore; this process is pointed at that master (ROS_MASTER_URI) so a later
    rospy.init_node joins it. The launch is terminated on exit."""
    port = free_port()
    os.environ["ROS_MASTER_URI"] = f"http://localhost:{port}"
    launch = subprocess.Popen(
        ["roslaunch", "-p", str(port), *launch_args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        time.sleep(startup)
        yield launch
    finally:
        launch.terminate()
        launch.wait(timeout=30)
