"""ObjectsModels (the original's): the containers Node A keeps what it learns of the task's
entities in. The detections themselves travel as the original's messages (PickUpObject,
PickUpObstacle); this module holds what the routine knows between its steps. No ROS."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class DeliveryTable:
    """A delivery table: its colour and where it stands in the map, from the extra part's
    observation or from the configuration; ``radius`` is its footprint's, for the poses
    round it."""

    colour: str
    x: float
    y: float
    radius: float

    @property
    def centre(self) -> tuple[float, float]:
        return (self.x, self.y)

    @property
    def disc(self) -> tuple[float, float, float]:
        """(x, y, radius): the table as an obstacle to stand clear of."""
        return (self.x, self.y, self.radius)


def delivery_tables(
    centres: dict[str, tuple[float, float]], radius: float
) -> dict[str, DeliveryTable]:
    """The tables by colour, from their centres."""
    return {colour: DeliveryTable(colour, x, y, radius) for colour, (x, y) in centres.items()}
