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
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from sim_bridge.scenario import load_scenario

TEST_DIR = Path(__file__).resolve().parent
ROSTESTS = sorted(TEST_DIR.glob("*.test"))
ROUTINE_TESTS = sorted((TEST_DIR / "routine").glob("*.test"))
# Upper bound on one .test file (each test inside also has its own time-limit).
ROSTEST_TIMEOUT_S = 3000  # wall s: a hang guard; the routine took 1100 s on a slow day


@dataclass(frozen=True)
class Case:
    """One test case of a rostest's JUnit results."""

    name: str
    outcome: str  # passed, failed, skipped
    message: str = ""


def _cases(path: Path) -> list[Case]:
    cases = []
    for case in ET.parse(path).getroot().iter("testcase"):
        bad = list(case.iter("failure")) + list(case.iter("error"))
        message = "\n".join(((b.get("message") or "") + "\n" + (b.text or "")).strip() for b in bad)
        outcome = "failed" if bad else "skipped" if list(case.iter("skipped")) else "passed"
        cases.append(Case(f"{path.name}::{case.get('name')}", outcome, message))
    return cases


def junit_cases(results_dir: Path) -> list[Case]:
    """The test cases under results_dir: the test nodes' own (rosunit-*.xml), and of rostest's
    one case a test node (its own file) those that failed — a node that crashed or never
    reported — or all of them where no node wrote its own."""
    own = [c for p in sorted(results_dir.rglob("rosunit-*.xml")) for c in _cases(p)]
    outer = [
        c
        for p in sorted(results_dir.rglob("*.xml"))
        if not p.name.startswith("rosunit-")
        for c in _cases(p)
    ]
    return own + [c for c in outer if c.outcome == "failed"] if own else outer


def summary_line(launch_file: Path, cases: list[Case], seconds: float) -> str:
    """One line a rostest: its cases by outcome, its time, and the cases that failed."""
    counts = {o: sum(c.outcome == o for c in cases) for o in ("passed", "failed", "skipped")}
    shown = ", ".join(f"{n} {o}" for o, n in counts.items() if n) or "no cases"
    failed = [c.name.split("::", 1)[1] for c in cases if c.outcome == "failed"]
    return f"{launch_file.name}: {shown} in {seconds:.0f} s" + (
        f" — failed: {', '.join(failed)}" if failed else ""
    )


@pytest.mark.ros
@pytest.mark.parametrize("launch_file", ROSTESTS, ids=lambda p: p.name)
def test_rostest(launch_file: Path, tmp_path: Path, request: pytest.FixtureRequest) -> None:
    run_rostest(launch_file, tmp_path, request)


@pytest.mark.ros
@pytest.mark.routine
@pytest.mark.parametrize("launch_file", ROUTINE_TESTS, ids=lambda p: p.name)
def test_routine_rostest(launch_file: Path, tmp_path: Path, request: pytest.FixtureRequest) -> None:
    run_rostest(launch_file, tmp_path, request)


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


def run_rostest(launch_file: Path, tmp_path: Path, request: pytest.FixtureRequest) -> None:
    """rostest ``launch_file``; fails with the failed cases' messages and rostest's output.
    Its one-line summary goes to the session's (conftest's ``pytest_terminal_summary``)."""
    results = tmp_path / "results"
    began = time.monotonic()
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
    cases = junit_cases(results)
    request.node.user_properties.append(
        ("rostest", summary_line(launch_file, cases, time.monotonic() - began))
    )
    output = (proc.stdout + proc.stderr)[-6000:]
    failures = [f"{c.name}: {c.message}" for c in cases if c.outcome == "failed"]
    assert not failures, "\n".join(failures) + "\n--- rostest output ---\n" + output
    assert cases, "rostest ran no test case\n" + output
    assert proc.returncode == 0, f"rostest exited {proc.returncode}\n{output}"


def test_the_summary_counts_the_nodes_cases_and_a_node_that_never_reported(tmp_path: Path) -> None:
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "rosunit-check.xml").write_text(
        '<testsuite><testcase name="test_a"/><testcase name="test_b"><failure message="boom">'
        'trace</failure></testcase><testcase name="test_c"><skipped/></testcase></testsuite>'
    )
    (tmp_path / "pkg" / "x.xml").write_text(  # rostest's own: one case a test node
        '<testsuite><testcase name="testcheck"/><testcase name="testother"><failure '
        'message="test [other] did not generate test results"/></testcase></testsuite>'
    )
    cases = junit_cases(tmp_path)
    assert [(c.name.split("::")[1], c.outcome) for c in cases] == [
        ("test_a", "passed"), ("test_b", "failed"), ("test_c", "skipped"), ("testother", "failed")
    ]  # fmt: skip
    assert "boom" in cases[1].message
    line = summary_line(Path("x.test"), cases, 12.3)
    assert line == "x.test: 1 passed, 2 failed, 1 skipped in 12 s — failed: test_b, testother"
