"""What the routine knows of the pick-up table's top: the tags seen and where, from which side,
and the bodies the depth camera saw with no tag on them. It decides which side to survey next
and which tags Node B must find before a pick. No ROS.
"""

from __future__ import annotations

import math

from tiago_routine.models.object_catalog import ObjectCatalog
from tiago_routine.operations.approach_poses import SIDES, PickTable, nearest_side

SAME_BODY = 0.05  # m: a body seen this near another (or near a tag) is that one

Body = tuple[float, float, float]  # map x, y and height above the table's top (m)


class TableKnowledge:
    """The tags seen (map x, y by id), the sides surveyed from, the tags each side's
    detections saw, the bodies with no tag seen, and where picked objects stood."""

    def __init__(self, table: PickTable, catalog: ObjectCatalog, first_side: str) -> None:
        self.table = table
        self.catalog = catalog
        self.first_side = first_side
        self.seen: dict[int, tuple[float, float]] = {}
        self.surveyed: set[str] = set()
        self.seen_from: dict[str, set[int]] = {}
        self.untagged: list[Body] = []
        self.picked_from: list[tuple[float, float]] = []

    def remember(self, positions: dict[int, tuple[float, float]], side: str) -> None:
        """A detection's tags, made from ``side``."""
        self.seen.update(positions)
        self.seen_from.setdefault(side, set()).update(positions)

    def picked(self, tag_id: int) -> None:
        """The object is off the table: its tag is no longer there, its spot is empty."""
        self.picked_from.append(self.seen.pop(tag_id))

    def unseen(self, to_pick: list[int]) -> tuple[int, ...]:
        """Of the objects ``to_pick``, those whose tags have not been seen yet."""
        return tuple(i for i in to_pick if i not in self.seen)

    def add_bodies(self, new: list[Body]) -> None:
        """The bodies with no tag seen become ``new`` (the last look's) and those earlier looks
        saw that it did not (a side sees what stands near it: a cube seen from the north can
        be hidden from the west), but for those where a tag has been seen since or an object
        was picked."""
        gone = [*self.seen.values(), *self.picked_from]
        kept = [
            (x, y, h)
            for x, y, h in self.untagged
            if all(math.hypot(x - bx, y - by) > SAME_BODY for bx, by, _ in new)
            and all(math.hypot(x - gx, y - gy) > SAME_BODY for gx, gy in gone)
        ]
        self.untagged = new + kept

    def survey_order(self, target: int, side: str) -> list[str]:
        """The sides clockwise from ``side`` (one corner between each): first those not
        surveyed yet, the sides nearest a body with no tag seen before the others (pickable
        objects stand within reach of their nearest edge, and the triangle's sloped tag faces
        it), those nearest a body as high as ``target`` first (of the catalogue's heights,
        its own is the nearest: the triangle 3 cm, the cube 5, the hexagon 10, the obstacles
        20); then the surveyed ones again (a picked object may have hidden a tag)."""
        start = SIDES.index(side or self.first_side)
        clockwise = [SIDES[(start + k) % len(SIDES)] for k in range(len(SIDES))]
        hinted = {nearest_side(self.table, x, y) for x, y, _ in self.untagged}
        likely = {
            nearest_side(self.table, x, y)
            for x, y, h in self.untagged
            if self.looks_like(target, h)
        }
        return sorted(
            clockwise,
            key=lambda s: (s in self.surveyed, s not in likely, s not in hinted),
        )

    def looks_like(self, tag_id: int, height: float) -> bool:
        """Whether a body ``height`` high is more likely ``tag_id``'s than any other shape's
        in the catalogue."""
        heights = {spec.height for spec in self.catalog.specs}
        return min(heights, key=lambda h: abs(h - height)) == self.catalog[tag_id].height

    def neighbourhood(self, target: int, side: str, radius: float) -> tuple[int, ...]:
        """The target and the tags seen within ``radius`` of it: Node B sweeps the head until
        it has found them (what is further away is remembered, not looked for), but for
        those a detection from ``side`` did not see (hidden from it: sweeping every view for
        an obstacle seen only from the other side costs ~7 s)."""
        tx, ty = self.seen[target]
        visible = self.seen_from.get(side)
        near = (
            i
            for i, (x, y) in self.seen.items()
            if math.hypot(x - tx, y - ty) <= radius and (visible is None or i in visible)
        )
        return (target, *sorted(i for i in near if i != target))
