"""table_survey.unexplained_bodies on synthetic depth points (map frame, no ROS)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from tiago_routine.operations.table_survey import SurveySettings, unexplained_bodies
from tiago_routine.util.paths import config_file

SETTINGS = SurveySettings.from_config(
    yaml.safe_load(config_file("routine.yaml").read_text())["survey"]
)
CENTRE, HALF, TOP = (7.825, -2.983), 0.4565, 0.775


def body(x: float, y: float, radius: float, height: float, step: float = 0.005) -> np.ndarray:
    """A depth camera's points on a body's top and sides (a square prism)."""
    xs, ys = np.meshgrid(np.arange(-radius, radius, step), np.arange(-radius, radius, step))
    top = np.column_stack([x + xs.ravel(), y + ys.ravel(), np.full(xs.size, TOP + height)])
    zs = np.arange(TOP + 0.02, TOP + height, step)
    side = np.column_stack([np.full(zs.size, x - radius), np.full(zs.size, y), zs])
    return np.vstack([top, side])


def table_top() -> np.ndarray:
    xs, ys = np.meshgrid(np.linspace(-HALF, HALF, 60), np.linspace(-HALF, HALF, 60))
    return np.column_stack([CENTRE[0] + xs.ravel(), CENTRE[1] + ys.ravel(), np.full(xs.size, TOP)])


def test_only_the_bodies_on_the_top_with_no_tag_seen_are_returned():
    tagged = body(8.10, -2.65, 0.025, 0.10)  # the hexagon, its tag seen
    hidden = body(7.77, -3.34, 0.03, 0.0325)  # the triangle, its tag facing away
    floor = body(7.0, -2.0, 0.05, 0.2) - [0, 0, TOP]  # beside the table, on the floor
    crumb = body(7.6, -2.8, 0.004, 0.02)  # a few points: noise, not a body
    points = np.vstack([table_top(), tagged, hidden, floor, crumb])
    found = unexplained_bodies(points, CENTRE, HALF, TOP, [(8.10, -2.65)], SETTINGS)
    assert len(found) == 1
    assert np.allclose(found[0][:2], (7.77, -3.34), atol=0.02)
    assert found[0][2] == pytest.approx(0.0325, abs=0.005)  # its height tells what it is


def test_with_every_tag_seen_or_nothing_above_the_top_there_is_no_body():
    points = np.vstack([table_top(), body(8.10, -2.65, 0.025, 0.10)])
    assert unexplained_bodies(points, CENTRE, HALF, TOP, [(8.11, -2.66)], SETTINGS) == []
    assert unexplained_bodies(table_top(), CENTRE, HALF, TOP, [], SETTINGS) == []
    assert unexplained_bodies(np.zeros((0, 3)), CENTRE, HALF, TOP, [], SETTINGS) == []
