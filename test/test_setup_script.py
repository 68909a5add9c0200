"""tools/setup.sh: a second run is a fast no-op; without apt it stops and names what is missing."""

import os
import shutil
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _setup() -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", str(ROOT / "tools/setup.sh")],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )


def test_a_second_setup_is_a_fast_no_op():
    # The first run brings the workspace up to date (pytest run by hand after a change to the
    # sources: it rebuilds, which is not what this test times); the second must do nothing.
    assert _setup().returncode == 0
    start = time.monotonic()
    proc = _setup()
    elapsed = time.monotonic() - start
    assert proc.returncode == 0, proc.stderr
    assert "workspace up to date" in proc.stdout
    assert elapsed < 10.0, f"no-op set-up took {elapsed:.1f} s"


def test_without_apt_it_stops_with_a_message(tmp_path):
    # A PATH with the basic tools the script needs, but no apt-get or dpkg.
    for tool in ("dirname", "sha256sum", "cut", "cat", "id", "sed", "grep"):
        os.symlink(shutil.which(tool), tmp_path / tool)
    proc = subprocess.run(
        ["/bin/bash", str(ROOT / "tools/setup.sh")],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
        env={"PATH": str(tmp_path), "HOME": str(tmp_path)},
    )
    assert proc.returncode != 0
    assert "apt-get/dpkg not found" in proc.stderr
    assert "Debian 12" in proc.stderr


def _workspace(environment: dict) -> str:
    return subprocess.run(
        ["bash", "-c", f'source {ROOT / "tools/paths.sh"} && printf %s "$TR_WS"'],
        capture_output=True,
        text=True,
        env={"HOME": os.environ["HOME"], "PATH": os.environ["PATH"], **environment},
        check=True,
    ).stdout


def test_a_shell_sourced_for_another_checkout_does_not_lend_it_its_workspace():
    own = _workspace({})
    assert _workspace({"TIAGO_ROUTINE_ROOT": str(ROOT), "TIAGO_ROUTINE_WS": "/tmp/ws"}) == "/tmp/ws"
    other = {"TIAGO_ROUTINE_ROOT": "/elsewhere/tiago_routine", "TIAGO_ROUTINE_WS": "/tmp/ws"}
    assert _workspace(other) == own


def _shared_venv(root: Path) -> str:
    return subprocess.run(
        ["bash", "-c", f'source {root / "tools/paths.sh"} && printf %s "$TR_VENV_SHARED"'],
        capture_output=True,
        text=True,
        env={"HOME": os.environ["HOME"], "PATH": os.environ["PATH"]},
        check=True,
    ).stdout


def test_checkouts_with_the_same_requirements_share_one_venv(tmp_path):
    roots = []
    for name in ("a", "b"):
        (tmp_path / name / "tools").mkdir(parents=True)
        shutil.copy(ROOT / "tools/paths.sh", tmp_path / name / "tools")
        shutil.copy(ROOT / "requirements.txt", tmp_path / name)
        roots.append(tmp_path / name)
    assert _shared_venv(roots[0]) == _shared_venv(roots[1]) == _shared_venv(ROOT)
    with (roots[1] / "requirements.txt").open("a") as requirements:
        requirements.write("toppra==0.6.10\n")
    assert _shared_venv(roots[1]) != _shared_venv(roots[0])
    # this checkout's .venv is the shared one, complete
    assert (ROOT / ".venv").resolve() == Path(_shared_venv(ROOT)).resolve()
    assert (Path(_shared_venv(ROOT)) / ".complete").is_file()
