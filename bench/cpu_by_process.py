#!/usr/bin/env python3
"""CPU seconds by process of whatever runs while a command runs: ``python
bench/cpu_by_process.py -- CMD ...`` runs CMD and prints, at its end, the CPU (user + system)
each process of the machine used meanwhile, named by its ROS node (``__name:=``) or its
script. Sampled from /proc every ``--period`` s; a process that starts and ends between two
samples is missed, one that ends after a sample counts up to that sample."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

TICKS = os.sysconf("SC_CLK_TCK")


def process_name(pid: int) -> str | None:
    """The ROS node's name, else the script's, else the program's; None once gone."""
    try:
        args = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return None
    words = [a.decode(errors="replace") for a in args if a]
    if not words:
        return None
    for word in words:
        if word.startswith("__name:="):
            return word.split(":=", 1)[1]
    for word in words[1:]:
        if word.endswith(".py") or ("/" in word and not word.startswith("-")):
            return Path(word).name
    return Path(words[0]).name


def cpu_seconds(pid: int, children: bool = False) -> float | None:
    """User + system CPU seconds of a process (and, with ``children``, of the children it
    waited for); None once it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    # utime, stime, then cutime, cstime
    return sum(int(value) for value in fields[11 : 15 if children else 13]) / TICKS


def parents() -> dict[int, int]:
    """Each process's parent (from /proc)."""
    found = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            found[int(entry)] = int(fields[1])
        except (OSError, IndexError, ValueError):
            continue
    return found


def process_tree(roots: list[int]) -> list[int]:
    """``roots`` (those still running) and every process descended from them."""
    children: dict[int, list[int]] = defaultdict(list)
    alive = parents()
    for pid, parent in alive.items():
        children[parent].append(pid)
    tree, stack = [], [r for r in roots if r in alive]
    while stack:
        pid = stack.pop()
        tree.append(pid)
        stack.extend(children.get(pid, []))
    return tree


class CpuSampler:
    """Accumulates each process's CPU since the sampler started, by name: of every process of
    the machine, or of the processes ``pids`` gives at each sample (a run's process trees,
    among others run at once)."""

    def __init__(self, pids: Callable[[], list[int]] | None = None) -> None:
        self._pids = pids or self._every_process
        self.start = {pid: cpu_seconds(pid) or 0.0 for pid in self._pids()}
        self.last: dict[int, tuple[str, float]] = {}

    @staticmethod
    def _every_process() -> list[int]:
        return [int(p) for p in os.listdir("/proc") if p.isdigit()]

    def sample(self) -> None:
        for pid in self._pids():
            seconds = cpu_seconds(pid)
            name = self.last[pid][0] if pid in self.last else process_name(pid)
            if seconds is not None and name is not None:
                self.last[pid] = (name, seconds - self.start.get(pid, 0.0))

    def by_name(self) -> dict[str, float]:
        totals: dict[str, float] = defaultdict(float)
        for name, seconds in self.last.values():
            totals[name] += seconds
        return {n: round(s, 1) for n, s in sorted(totals.items(), key=lambda i: -i[1]) if s >= 0.1}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--period", type=float, default=1.0, help="s between samples")
    parser.add_argument("--json", help="write the figures here too")
    parser.add_argument("--quiet", action="store_true", help="print one line, not every process")
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("no command")
    sampler = CpuSampler()
    began = time.monotonic()
    proc = subprocess.Popen(command)
    while proc.poll() is None:
        time.sleep(args.period)
        sampler.sample()
    wall = time.monotonic() - began
    totals = sampler.by_name()
    figures = {
        "wall_s": round(wall, 1),
        "cpu_s": round(sum(totals.values()), 1),
        "by_process": totals,
    }
    if args.quiet:
        top = ", ".join(f"{name} {seconds:.0f}" for name, seconds in list(totals.items())[:6])
        print(f"[cpu] {figures['cpu_s']:.0f} CPU s in {wall:.0f} s wall: {top} ...")
    else:
        print(json.dumps(figures, indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1) + "\n")
    return proc.returncode


if __name__ == "__main__":
    sys.exit(main())
