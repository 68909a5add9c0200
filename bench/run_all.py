"""`make bench`: every benchmark on fixed seeds, one after the other (they share two cores:
running them together would spoil each other's figures), then one summary.

Writes each bench's figures to ``bench/results/<name>.json`` and all of them to
``bench/results/latest.json`` and ``bench/results/latest.md`` (a Markdown table, as the
README shows). The table is built from every ``bench/results/<name>.json``, each row with the
date and commit its file was measured on, so a bench run on its own (``--json``) shows there
too. ``--only routine manipulation`` runs a subset; ``--table`` runs nothing and rebuilds the
table; ``--routine-seeds N`` sets the routine's seed count (each run is several minutes).

    python bench/run_all.py [--only NAME ...] [--table] [--routine-seeds 10]
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
from pathlib import Path

from results_file import PROVENANCE, provenance, utc_stamp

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
    return {"exit": code, "wall_s": round(time.monotonic() - began, 1), "arguments": arguments}


def from_file(name: str) -> dict:
    """A bench's figures and provenance from its results file (empty when there is none)."""
    path = RESULTS / f"{name}.json"
    if not path.exists():
        return {}
    data = json.loads(path.read_text())
    date, commit = provenance(path, data)
    figures = {k: v for k, v in data.get("summary", data).items() if k not in PROVENANCE}
    return {"summary": flatten(figures), "date": date, "commit": commit}


def markdown(results: dict, stamp: str) -> str:
    lines = [
        f"Benchmarks on {platform.node()} ({platform.machine()}), the table built {stamp} by "
        "`bench/run_all.py`; each bench's last row says when and on which commit it was measured",
        "",
        "| bench | figure | value |",
        "|---|---|---|",
    ]
    for name, result in results.items():
        if not result.get("summary"):
            lines.append(f"| {name} | (no figures: exit {result.get('exit')}) | |")
        for key, value in result.get("summary", {}).items():
            shown = f"{value:.3f}" if isinstance(value, float) else value
            lines.append(f"| {name} | {key} | {shown} |")
        when = f"{result.get('date', '?')}, {result.get('commit', '?')}"
        lines.append(f"| {name} | measured on, at | {when} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", choices=sorted(BENCHES), help="these benches")
    parser.add_argument("--table", action="store_true", help="run nothing; rebuild the table")
    parser.add_argument("--routine-seeds", type=int, help="the routine bench's seed count")
    args = parser.parse_args()
    benches = {k: list(v) for k, v in BENCHES.items() if not args.only or k in args.only}
    if args.table:
        benches = {}
    if args.routine_seeds and "routine" in benches:
        benches["routine"] = ["--seeds", str(args.routine_seeds)]
    RESULTS.mkdir(exist_ok=True)
    stamp = utc_stamp()
    latest = RESULTS / "latest.json"
    # the exit codes and wall times of the benches not run now, from the last run
    results = json.loads(latest.read_text())["benches"] if latest.exists() else {}
    for name, arguments in benches.items():
        results[name] = run(name, arguments)
    for name in BENCHES:
        results[name] = {**results.get(name, {}), **from_file(name)}
    latest.write_text(json.dumps({"date": stamp, "benches": results}, indent=2))
    table = markdown(results, stamp)
    (RESULTS / "latest.md").write_text(table)
    print(table)
    sys.exit(0 if all(results[name].get("exit") == 0 for name in benches) else 1)


if __name__ == "__main__":
    main()
