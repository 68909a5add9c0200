"""ComputerVisionUtils (the original's): the delivery tables' candidates among the laser's
circles and their colours in the camera's image, in HSV (OpenCV), assigned one-to-one
(Hungarian method, scipy). Pure: circles, pixels and images in, numbers out. No ROS.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from tiago_routine.errors import TiagoRoutineError
from tiago_routine.util.circle import Circle
from tiago_routine.util.settings import from_section


class DeliveryTablesError(TiagoRoutineError):
    """The delivery tables or their colours could not be told apart."""


@dataclass(frozen=True)
class TablesSettings:
    radius: float = 0.21  # a delivery table's (room.yaml)
    radius_tolerance: float = 0.02  # circles within this of ``radius`` are candidates
    # ... and within this when those are too few: a far table's fit is off by more (0.233 m at
    # 4.1 m in bench seed 6: five more looks); a cone let in is told apart by its colour
    loose_tolerance: float = 0.04
    merge_distance: float = 0.15  # circles nearer than this are one table
    sample_heights: tuple[float, ...] = (0.2, 0.35, 0.5)  # m: points of the axis projected
    patch_half: int = 6  # px around each projected point
    min_saturation: int = 90  # OpenCV HSV, 0-255
    min_value: int = 40
    # OpenCV hue (0-180) ranges of each colour.
    hues: dict = field(
        default_factory=lambda: {
            "red": [[0, 10], [170, 180]],
            "green": [[40, 85]],
            "blue": [[100, 130]],
        }
    )
    min_fraction: float = 0.5  # of a patch's pixels in the assigned colour
    looks: int = 2  # images per table before giving up on its colour
    max_bearing: float = 1.1  # rad off the robot's heading the head looks (pan limit 1.31)
    # rad the aim may miss a table by: its patch is found by projection, it need only be in view
    # (a table 0.7 m ahead lies 1.5 deg below the head's tilt limit)
    aim_tolerance: float = 0.17
    timeout: float = 10.0  # wall s for an image after the head moved

    @classmethod
    def from_config(cls, config: dict) -> TablesSettings:
        return from_section(cls, config)


def table_candidates(
    circles: list[Circle], settings: TablesSettings, needed: int = 0
) -> list[Circle]:
    """The circles of a delivery table's radius, duplicates (seen from two headings) merged
    into their mean; when fewer than ``needed``, those within ``loose_tolerance`` of it."""
    found = _within(circles, settings, settings.radius_tolerance)
    if len(found) < needed:
        found = _within(circles, settings, settings.loose_tolerance)
    return found


def _within(circles: list[Circle], settings: TablesSettings, tolerance: float) -> list[Circle]:
    kept: list[list[Circle]] = []
    for circle in circles:
        if abs(circle.radius - settings.radius) > tolerance:
            continue
        for group in kept:
            if math.hypot(group[0].x - circle.x, group[0].y - circle.y) < settings.merge_distance:
                group.append(circle)
                break
        else:
            kept.append([circle])
    return [
        Circle(
            float(np.mean([c.x for c in g])),
            float(np.mean([c.y for c in g])),
            float(np.mean([c.radius for c in g])),
        )
        for g in kept
    ]


def project(points_camera: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Pixels (u, v) of points in the optical frame (z forward); NaN for points behind."""
    points = np.atleast_2d(points_camera).astype(float)
    pixels = np.full((len(points), 2), np.nan)
    ahead = points[:, 2] > 1e-6
    homogeneous = (k @ points[ahead].T).T
    pixels[ahead] = homogeneous[:, :2] / homogeneous[:, 2:3]
    return pixels


def colour_fractions(
    rgb: np.ndarray, pixels: np.ndarray, settings: TablesSettings
) -> dict[str, float]:
    """Fraction of the patches' pixels (around each pixel in ``pixels``) in each colour."""
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)
    height, width = hsv.shape[:2]
    h = settings.patch_half
    patches = []
    for u, v in pixels:
        if not (np.isfinite(u) and np.isfinite(v)):
            continue
        u, v = round(float(u)), round(float(v))
        if h <= u < width - h and h <= v < height - h:
            patches.append(hsv[v - h : v + h + 1, u - h : u + h + 1].reshape(-1, 3))
    if not patches:
        return dict.fromkeys(settings.hues, 0.0)
    pixels_hsv = np.concatenate(patches)
    vivid = (pixels_hsv[:, 1] >= settings.min_saturation) & (pixels_hsv[:, 2] >= settings.min_value)
    fractions = {}
    for colour, ranges in settings.hues.items():
        inside = np.zeros(len(pixels_hsv), bool)
        for low, high in ranges:
            inside |= (pixels_hsv[:, 0] >= low) & (pixels_hsv[:, 0] <= high)
        fractions[colour] = float(np.mean(inside & vivid))
    return fractions


def assign_colours(
    scores: list[dict[str, float]], colours: list[str], min_fraction: float
) -> dict[str, int]:
    """Each colour to a different candidate (index into ``scores``), maximizing the summed
    fractions; raises DeliveryTablesError naming what is missing or unsure."""
    if len(scores) < len(colours):
        raise DeliveryTablesError(
            f"{len(scores)} delivery table(s) found by the laser, {len(colours)} needed"
        )
    matrix = np.array([[s.get(c, 0.0) for c in colours] for s in scores])
    rows, cols = linear_sum_assignment(-matrix)
    assignment = {colours[c]: int(r) for r, c in zip(rows, cols, strict=True)}
    unsure = [
        f"{colour} ({matrix[index, colours.index(colour)]:.0%} at candidate {index})"
        for colour, index in assignment.items()
        if matrix[index, colours.index(colour)] < min_fraction
    ]
    if unsure:
        raise DeliveryTablesError(
            "unsure of the colours: " + ", ".join(unsure) + f"; fractions {np.round(matrix, 2)}"
        )
    return assignment


def tell_colours(
    candidates: list[Circle],
    offsets: list[float],
    look: Callable[[Circle], dict[str, float]],
    colours: list[str],
    min_fraction: float,
    max_bearing: float,
) -> dict[str, int]:
    """Each colour's candidate (index), looking (``look``: its colour fractions) at those
    within the head's reach first (``offsets``: bearing off the robot's heading; beyond
    ``max_bearing`` the base must turn) and stopping once the colours are told one-to-one:
    an extra circle (a cone behind) is then not faced at all. Raises DeliveryTablesError
    when every candidate has been looked at and they still are not."""
    order = sorted(
        range(len(candidates)), key=lambda i: (abs(offsets[i]) > max_bearing, offsets[i])
    )
    scores: dict[int, dict[str, float]] = {}
    for index in order:
        scores[index] = look(candidates[index])
        if len(scores) < len(colours):
            continue
        looked = list(scores)
        try:
            assignment = assign_colours([scores[i] for i in looked], colours, min_fraction)
        except DeliveryTablesError:
            if len(scores) == len(candidates):
                raise
            continue
        return {colour: looked[row] for colour, row in assignment.items()}
    return assign_colours([], colours, min_fraction)  # fewer candidates than colours: raises


SAME_SPOT = 0.3  # m: looks from robot positions this near see a table alike


class TableLooks:
    """The colour fractions of every look at a table, and where the robot stood: a colour told
    stays told for a table at the same place (``merge_distance``), and what a look could not
    tell it cannot tell from the same spot (within ``same_spot``) either, so neither is looked
    at again (a cone behind the robot faced again and again from one spot: a turn each)."""

    def __init__(
        self, merge_distance: float, min_fraction: float, same_spot: float = SAME_SPOT
    ) -> None:
        self.merge_distance = merge_distance
        self.min_fraction = min_fraction
        self.same_spot = same_spot
        self._looks: list[tuple[Circle, tuple[float, float], dict[str, float]]] = []

    def record(self, table: Circle, spot: tuple[float, float], fractions: dict[str, float]):
        """A look at ``table`` from the robot's position ``spot``."""
        self._looks.append((table, spot, dict(fractions)))

    def recall(self, table: Circle, spot: tuple[float, float]) -> dict[str, float] | None:
        """The fractions of an earlier look that stands for a look at ``table`` from
        ``spot``, or None: look."""
        for looked, (lx, ly), fractions in self._looks:
            same_table = math.hypot(looked.x - table.x, looked.y - table.y)
            if same_table < self.merge_distance and (
                max(fractions.values()) >= self.min_fraction
                or math.hypot(lx - spot[0], ly - spot[1]) < self.same_spot
            ):
                return fractions
        return None
