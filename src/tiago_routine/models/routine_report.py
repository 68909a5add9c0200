"""The routine's report: what happened to each object, the tables found, the phases' times,
the visited steps and the navigation legs (Node A writes it as JSON). Plain data."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass
class ObjectReport:
    id: int
    name: str
    colour: str
    position_in_order: int
    picked: bool = False
    delivered: bool = False
    table: tuple[float, float] | None = None  # where Node A put it (map)
    pick_attempts: int = 0
    reason: str = ""


@dataclass
class RoutineReport:
    order: list[int]
    extra_points: bool
    objects: list[ObjectReport] = field(default_factory=list)
    tables: dict[str, tuple[float, float]] = field(default_factory=dict)
    tables_source: str = ""
    phases: dict[str, dict[str, float]] = field(default_factory=dict)  # sim / wall s
    steps: list[str] = field(default_factory=list)  # the visited tree nodes, in order
    # every navigation: label, sim s, passed (a waypoint driven past)
    legs: list[dict[str, Any]] = field(default_factory=list)
    error: str = ""

    @property
    def delivered(self) -> int:
        return sum(o.delivered for o in self.objects)

    def as_dict(self) -> dict:
        data = asdict(self)
        data["delivered"] = self.delivered
        return data
