"""A bench's figures on disk: every results file says when and on which commit it was measured,
so a table built from several files gives each row its own date (``bench/run_all.py``)."""

from __future__ import annotations

import json
import subprocess
from datetime import UTC, datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROVENANCE = ("date", "commit")


def _git(*arguments: str) -> str:
    return subprocess.run(
        ["git", *arguments], cwd=ROOT, capture_output=True, text=True, check=False
    ).stdout.strip()


def current_commit() -> str:
    """HEAD's short hash, with "+changes" when the tree differs from it (the figures then
    measured code that no commit holds)."""
    commit = _git("rev-parse", "--short", "HEAD") or "unknown"
    return f"{commit}+changes" if _git("status", "--porcelain", "--untracked-files=no") else commit


def utc_stamp() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")


def write_results(path: str | Path, figures: dict) -> None:
    """``figures`` as JSON at ``path``, stamped with the UTC date and the commit."""
    stamp = {"date": utc_stamp(), "commit": current_commit()}
    Path(path).write_text(json.dumps({**stamp, **figures}, indent=2))


def provenance(path: Path, data: dict) -> tuple[str, str]:
    """(date, commit) of a results file: its stamp, else the commit that last changed it
    (files written before the stamp)."""
    if all(key in data for key in PROVENANCE):
        return data["date"], data["commit"]
    logged = _git("log", "-1", "--format=%cs %h", "--", str(path.relative_to(ROOT))).split()
    return (logged[0], f"{logged[1]} (the file's commit)") if len(logged) == 2 else ("?", "?")
