"""Runs every rostest integration test (``test/*.test``) and asserts on its JUnit results.

One pytest run thus covers the unit tests and the rostests, with one summary. Each ``.test``
file starts its own roscore (rostest's private port), real nodes, and test nodes that assert on
ground truth; their results come back as JUnit XML, which is read here. The full-routine
rostests beyond the default scene (``test/routine/*.test``, ~7-15 min each) are marked
``routine``: ``make test-routines`` runs them, ``make test`` leaves them out.
"""

from __future__ import annotations

import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from sim_bridge.scenario import load_scenario

TEST_DIR = Path(__file__).resolve().parent
ROSTESTS = sorted(TEST_DIR.glob("*.test"))
ROUTINE_TESTS = sorted((TEST_DIR / "routine").glob("*.test"))
# Upper bound on one .test file (each test inside also has its own time-limit).
ROSTEST_TIMEOUT_S = 3000  # wall s: a hang guard; the routine took 1100 s on a slow day


def _junit_totals(results_dir: Path) -> tuple[int, list[str]]:
    """Number of test cases and the failure messages in every JUnit file under results_dir."""
    cases, failures = 0, []
    for path in results_dir.rglob("*.xml"):
        root = ET.parse(path).getroot()
        for case in root.iter("testcase"):
            cases += 1
            for bad in list(case.iter("failure")) + list(case.iter("error")):
                text = (bad.get("message") or "") + "\n" + (bad.text or "")
                failures.append(f"{path.name}::{case.get('name')}: {text.strip()}")
    return cases, failures


@pytest.mark.ros
@pytest.mark.parametrize("launch_file", ROSTESTS, ids=lambda p: p.name)
def test_rostest(launch_file: Path, tmp_path: Path) -> None:
    run_rostest(launch_file, tmp_path)


@pytest.mark.ros
@pytest.mark.routine
@pytest.mark.parametrize("launch_file", ROUTINE_TESTS, ids=lambda p: p.name)
def test_routine_rostest(launch_file: Path, tmp_path: Path) -> None:
    run_rostest(launch_file, tmp_path)


def _args(launch_file: Path) -> dict[str, str]:
    root = ET.parse(launch_file).getroot()
    return {a.get("name"): a.get("value") for a in root.iter("arg") if a.get("value")}


@pytest.mark.parametrize("launch_file", ROUTINE_TESTS, ids=lambda p: p.name)
def test_a_seeded_routine_starts_where_its_scene_puts_the_robot(launch_file: Path) -> None:
    args = _args(launch_file)
    if not args.get("seed"):
        pytest.skip("the default scene")
    robot = load_scenario(seed=int(args["seed"])).robot
    start = yaml.safe_load(args["initial_pose"])
    assert start == pytest.approx([robot.x, robot.y, robot.yaw], abs=1e-3)


def run_rostest(launch_file: Path, tmp_path: Path) -> None:
    results = tmp_path / "results"
    env = dict(os.environ, ROS_HOME=str(tmp_path / "ros_home"), ROS_LOG_DIR=str(tmp_path / "log"))
    proc = subprocess.run(
        [
            "rostest",
            "--results-base-dir",
            str(results),
            "--results-filename",
            f"{launch_file.stem}.xml",
            str(launch_file),
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=ROSTEST_TIMEOUT_S,
        check=False,
    )
    cases, failures = _junit_totals(results)
    output = (proc.stdout + proc.stderr)[-6000:]
    assert not failures, "\n".join(failures) + "\n--- rostest output ---\n" + output
    assert cases > 0, "rostest ran no test case\n" + output
    assert proc.returncode == 0, f"rostest exited {proc.returncode}\n{output}"
