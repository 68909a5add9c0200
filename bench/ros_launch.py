"""Shared by the ROS benchmarks: roslaunch on a private master port (a rospy node then joins
it), and printing the figures."""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import time
from collections.abc import Iterator

from results_file import write_results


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


def report(summary: dict, runs: list, json_path: str | None) -> None:
    """Print a benchmark's summary, one figure a line; with ``json_path`` also write it and
    the per-run details there."""
    width = max(len(key) for key in summary) + 2
    for key, value in summary.items():
        shown = f"{value:.3f}" if isinstance(value, float) else value
        print(f"{key:{width}s} {shown}")
    if json_path:
        write_results(json_path, {"summary": summary, "runs": runs})
