"""`make bench`: every benchmark on fixed seeds, one after the other (they share two cores:
running them together would spoil each other's figures), then one summary.

Writes each bench's figures to ``bench/results/<name>.json`` and all of them to
``bench/results/latest.json`` and ``bench/results/latest.md`` (a Markdown table, as the
README shows). ``--only routine manipulation`` runs a subset (the other benches' last figures
stay, each with its date); ``--routine-seeds N`` sets the routine's seed count (each run is
several minutes).

    python bench/run_all.py [--only NAME ...] [--routine-seeds 10]
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

BENCH_DIR = Path(__file__).resolve().parent
RESULTS = BENCH_DIR / "results"
# name -> arguments: fixed seeds and durations, so that runs compare.
BENCHES = {
    "bridge": ["--seconds", "15"],
    "world": ["--seconds", "20"],
    "perception": ["--seeds", "10"],
    "node_b": ["--seeds", "10"],
    "navigation": ["--laps", "2"],
    "manipulation": ["--seeds", "10"],
    "observation": ["--scenes", "100"],
    "routine": ["--seeds", "10"],
}
BENCH_TIMEOUT_S = 4 * 3600.0


def flatten(figures: dict, prefix: str = "") -> dict:
    """Nested figures as ``group.figure``: value; per-run lists left out."""
    flat = {}
    for key, value in figures.items():
        if isinstance(value, dict):
            flat.update(flatten(value, f"{prefix}{key}."))
        elif not isinstance(value, list):
            flat[f"{prefix}{key}"] = value
    return flat


def run(name: str, arguments: list[str]) -> dict:
    out = RESULTS / f"{name}.json"
    out.unlink(missing_ok=True)
    began = time.monotonic()
    command = [sys.executable, str(BENCH_DIR / f"bench_{name}.py"), *arguments, "--json", str(out)]
    print(f"[bench] {name}: {' '.join(command[1:])}", flush=True)
    try:
        code = subprocess.run(command, timeout=BENCH_TIMEOUT_S, check=False).returncode
    except subprocess.TimeoutExpired:
        code = "timeout"
    wall = round(time.monotonic() - began, 1)
    data = json.loads(out.read_text()) if out.exists() else {}
    summary = flatten(data.get("summary", data))
    return {"exit": code, "wall_s": wall, "arguments": arguments, "summary": summary}


def markdown(results: dict, stamp: str) -> str:
    lines = [
        f"Benchmarks of {stamp} ({platform.node()}, {platform.machine()}; `make bench`)",
        "",
        "| bench | figure | value |",
        "|---|---|---|",
    ]
    for name, result in results.items():
        if not result["summary"]:
            lines.append(f"| {name} | (no figures: exit {result['exit']}) | |")
        for key, value in result["summary"].items():
            shown = f"{value:.3f}" if isinstance(value, float) else value
            lines.append(f"| {name} | {key} | {shown} |")
        when = f"{result.get('date', stamp)}, {result.get('commit', 'commit unknown')}"
        lines.append(f"| {name} | bench wall time (s), run on, at | {result['wall_s']}, {when} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", choices=sorted(BENCHES), help="these benches")
    parser.add_argument("--routine-seeds", type=int, help="the routine bench's seed count")
    args = parser.parse_args()
    benches = {k: list(v) for k, v in BENCHES.items() if not args.only or k in args.only}
    if args.routine_seeds and "routine" in benches:
        benches["routine"] = ["--seeds", str(args.routine_seeds)]
    RESULTS.mkdir(exist_ok=True)
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    commit = (
        subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False
        ).stdout.strip()
        or "unknown"
    )
    results = {name: run(name, arguments) for name, arguments in benches.items()}
    for result in results.values():
        result["date"], result["commit"] = stamp, commit
    latest = RESULTS / "latest.json"
    if args.only and latest.exists():  # a subset refreshes its rows, the others stay
        results = {**json.loads(latest.read_text())["benches"], **results}
    latest.write_text(json.dumps({"date": stamp, "benches": results}, indent=2))
    table = markdown(results, stamp)
    (RESULTS / "latest.md").write_text(table)
    print(table)
    sys.exit(0 if all(r["exit"] == 0 for r in results.values()) else 1)


if __name__ == "__main__":
    main()
