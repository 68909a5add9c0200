"""The check after a place (operations.place_check): the object's depth points round the
place point reach its height above the table, or the place failed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.operations.place_check import PlaceCheckSettings, place_failure

TOP = 0.705
SETTINGS = PlaceCheckSettings(radius=0.08, min_points=20, height_tolerance=0.01)


@pytest.fixture(scope="module")
def catalog():
    return load_catalog()


def _seen(centre, half, heights, spacing=0.005) -> np.ndarray:
    """A camera's points on a body's top and sides, and on the bare table round it."""
    xs = np.arange(centre[0] - half, centre[0] + half + 1e-9, spacing)
    ys = np.arange(centre[1] - half, centre[1] + half + 1e-9, spacing)
    body = [[x, y, TOP + h] for x in xs for y in ys for h in heights]
    table = [[x, y, TOP] for x in np.arange(0.5, 1.0, 0.01) for y in np.arange(-0.2, 0.2, 0.01)]
    return np.array(body + table)


def test_an_upright_object_at_the_place_point_passes(catalog):
    cube = catalog.by_name("red_cube")
    points = _seen((0.75, 0.0), 0.025, np.linspace(0.0, cube.height, 6))
    assert place_failure(points, (0.755, 0.005), TOP, cube, SETTINGS) is None


def test_an_object_that_rolled_off_or_toppled_fails_with_why(catalog):
    hexagon = catalog.by_name("blue_hexagon")
    table_only = _seen((0.75, 0.0), 0.0, [0.0])
    assert "fell or rolled off" in place_failure(table_only, (0.75, 0.0), TOP, hexagon, SETTINGS)
    on_its_side = 2 * 0.05 * math.cos(math.pi / 6)  # the hexagon's height lying down
    points = _seen((0.75, 0.0), 0.05, np.linspace(0.0, on_its_side, 6))
    why = place_failure(points, (0.75, 0.0), TOP, hexagon, SETTINGS)
    assert why and "not upright" in why and "8.7 cm" in why
    upright = _seen((0.75, 0.0), 0.04, np.linspace(0.0, hexagon.height, 6))
    assert place_failure(upright, (0.75, 0.0), TOP, hexagon, SETTINGS) is None
    elsewhere = place_failure(upright, (0.75, 0.2), TOP, hexagon, SETTINGS)  # 20 cm away
    assert elsewhere and "rolled off" in elsewhere
