"""NavigationModels (the original's): the steps of the navigation tree.

Each step is a pose the robot takes and what it does there. As in the original's tree, a step's
heading is either prefixed (``*N``), towards the next step's position (``N``), or a re-oriented
copy of a position towards the next step (``~N``). Pick-up and delivery steps whose pose is
not known when the tree is built (the object's side of the table, the table of its colour) are
resolved when the depth-first visit reaches them, and the crossings round the pick-up table's
corners on the way there (``N`` steps, computed from the table the sensors found) join the
tree then, above the step that needed them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import Enum


class PoseKind(Enum):
    CROSSING = "crossing"  # a waypoint: nothing is done there
    PICKUP = "pick-up"  # the pick-up routine: Node B, then Node C's pick
    DELIVERY = "delivery"  # the delivery routine: Node C's place
    OBSERVATION = "observation"  # the extra part: DeliveryTablesDetector


class Heading(Enum):
    FIXED = "*"  # position and yaw prefixed
    TOWARDS_NEXT = ""  # yaw = angle(N_i, N_i+1)
    REORIENTED = "~"  # the previous step's position, yaw towards the next step


@dataclass(frozen=True)
class NavigationStep:
    name: str
    kind: PoseKind
    x: float | None = None  # map frame; None until resolved
    y: float | None = None
    yaw: float | None = None  # rad; None: from the heading rule
    heading: Heading = Heading.FIXED
    target: int | None = None  # tag id of the object picked or delivered here
    colour: str | None = None  # of that object (its delivery table's colour)
    where: str = ""  # a crossing's corner of the pick-up table ("northeast", ...)

    @property
    def resolved(self) -> bool:
        return self.x is not None and self.y is not None

    @property
    def label(self) -> str:
        """The original's notation: ``*N``, ``N`` or ``~N``."""
        return f"{self.heading.value}{self.name}"

    def at(self, x: float, y: float, yaw: float | None = None) -> NavigationStep:
        return replace(self, x=float(x), y=float(y), yaw=None if yaw is None else float(yaw))


def heading_towards(step: NavigationStep, following: NavigationStep | None) -> float | None:
    """The yaw a ``N`` or ``~N`` step takes: towards the following step's position (None when
    there is none or it is not resolved yet: keep the step's own yaw)."""
    if following is None or not following.resolved or not step.resolved:
        return step.yaw
    if math.hypot(following.x - step.x, following.y - step.y) < 1e-6:
        return step.yaw
    return math.atan2(following.y - step.y, following.x - step.x)
