"""The pick's depth layer (operations.table_occupancy) on depth frames ray-cast through boxes:
what no detection explains and what the camera did not see become boxes on the table; what it
saw free, the detections and the robot's own arm do not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tiago_routine.models.planning_scene import CollisionObject
from tiago_routine.operations.manipulation_scene import SceneSettings, table_disc, table_slab
from tiago_routine.operations.table_occupancy import table_occupancy
from tiago_routine.util.depth_image import DepthFrame

SETTINGS = SceneSettings()
TOP = 0.775
TABLE = table_slab(np.array([0.95, 0.0]), TOP, 0.913, SETTINGS, 0.0)
HEIGHT = 0.21  # the tallest object, padded
K = np.array([[138.6, 0.0, 79.5], [0.0, 138.6, 59.5], [0.0, 0.0, 1.0]])  # 160 x 120, ~60 deg
CAMERA = np.array([0.1, 0.0, 1.25])  # the head's optical centre over the base


def _box(name, centre, half, yaw=0.0) -> CollisionObject:
    turn = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
    return CollisionObject(name, "box", tuple(half), tuple(centre), turn)


def _rotation(pan: float, tilt: float) -> np.ndarray:
    """The optical frame (x right, y down, z ahead) of a head turned by pan, tilted down."""
    c = math.cos(tilt)
    forward = np.array([c * math.cos(pan), c * math.sin(pan), -math.sin(tilt)])
    right = np.array([math.sin(pan), -math.cos(pan), 0.0])
    return np.column_stack([right, np.cross(forward, right), forward])


def _frame(boxes: list[CollisionObject], pan=0.0, tilt=0.65) -> DepthFrame:
    """A depth frame of ``boxes`` over the floor, the table's top among them."""
    rotation = _rotation(pan, tilt)
    v, u = np.mgrid[0:120, 0:160]
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, float)], -1)
    rays = rays.reshape(-1, 3) @ rotation.T  # the optical z of a point t along a ray is t
    depth = np.where(rays[:, 2] < 0, -CAMERA[2] / np.minimum(rays[:, 2], -1e-9), np.inf)
    for box in boxes:
        turn = box.rotation
        origin = (CAMERA - box.position) @ turn
        local = rays @ turn
        with np.errstate(divide="ignore", invalid="ignore"):
            near = (-np.asarray(box.size) - origin) / local
            far = (np.asarray(box.size) - origin) / local
        enter = np.nanmax(np.minimum(near, far), axis=1)
        leave = np.nanmin(np.maximum(near, far), axis=1)
        hit = (enter <= leave) & (enter > 0)
        depth = np.where(hit & (enter < depth), enter, depth)
    return DepthFrame(depth.reshape(120, 160), K, rotation, CAMERA)


TABLE_TOP = _box("top", (0.95, 0.0, TOP - 0.03), (0.4565, 0.4565, 0.03))
CUBE = _box("red_cube", (0.66, 0.0, TOP + 0.025), (0.025, 0.025, 0.025))
DETECTED = [CUBE.padded(SETTINGS.padding)]


def _covered(occupancy, point) -> bool:
    return any(box.contains(np.asarray(point, float)) for box in occupancy.boxes)


def test_a_body_no_detection_explains_stands_on_the_table_as_seen_and_the_detection_leaves_none():
    """A 6 cm body 12 cm tall 3 cm beside the detected cube: boxed round its points up to its
    top; the cube, seen 2 cm longer than detected (a depth edge, a detection's error), and
    the table's top seen bare, are not."""
    body = _box("body", (0.66, 0.085, TOP + 0.06), (0.03, 0.03, 0.06))
    longer = _box("cube", (0.67, 0.0, TOP + 0.025), (0.035, 0.025, 0.025))
    frame = _frame([TABLE_TOP, longer, body])
    occupancy = table_occupancy([frame], TABLE, DETECTED, SETTINGS, HEIGHT)
    assert occupancy.seen_cells >= 4
    for corner in ((0.635, 0.06), (0.685, 0.11), (0.66, 0.085)):
        assert _covered(occupancy, (*corner, TOP + 0.11)), corner
    under = [b for b in occupancy.boxes if b.contains([0.66, 0.085, TOP + 0.01])]
    tops = [b.position[2] + b.size[2] for b in under]
    assert max(tops) == pytest.approx(TOP + 0.12 + SETTINGS.padding, abs=SETTINGS.depth_layer)
    for free in ((0.72, 0.0), (0.60, 0.0), (0.66, -0.05), (0.8, -0.15), (0.75, 0.2)):  # by the cube
        assert not _covered(occupancy, (*free, TOP + 0.02)), free
    clear = table_occupancy([_frame([TABLE_TOP, longer])], TABLE, DETECTED, SETTINGS, HEIGHT)
    assert clear.seen_cells == 0
    assert not any(_covered(clear, (x, y, TOP + 0.02)) for x in (0.6, 0.8) for y in (-0.2, 0.2))


def test_space_out_of_view_stands_to_the_tallest_object_until_a_frame_sees_it():
    """Looking ahead, the near edge's corners are out of the image: boxes as tall as the
    tallest object; the far half, whose feet are seen (only its upper layers are out of
    view), is clear: what stands on the top shows at its foot. A look to the side clears the
    corner it sees."""
    ahead = _frame([TABLE_TOP, CUBE])
    occupancy = table_occupancy([ahead], TABLE, DETECTED, SETTINGS, HEIGHT)
    assert occupancy.unseen_cells > 0 and occupancy.seen_cells == 0
    corner = (0.56, -0.38, TOP + 0.05)
    assert _covered(occupancy, corner) and not _covered(occupancy, (1.35, 0.0, TOP + 0.05))
    assert max(b.position[2] + b.size[2] for b in occupancy.boxes) == pytest.approx(
        TOP + HEIGHT + SETTINGS.padding
    )
    both = [ahead, _frame([TABLE_TOP, CUBE], pan=-0.6, tilt=0.75)]
    assert not _covered(table_occupancy(both, TABLE, DETECTED, SETTINGS, HEIGHT), corner)


def test_a_body_whose_top_is_out_of_view_stands_to_the_tallest_object():
    """Seed 41's obstacle: at the image's side, its foot seen, its top not (the image's
    edge leans in above the table): it may be as tall as anything the table holds."""
    obstacle = _box("obstacle", (0.8, -0.40, TOP + 0.1), (0.05, 0.05, 0.1))
    occupancy = table_occupancy(
        [_frame([TABLE_TOP, CUBE, obstacle])], TABLE, DETECTED, SETTINGS, HEIGHT
    )
    assert occupancy.seen_cells > 0
    assert _covered(occupancy, (0.8, -0.44, TOP + 0.19))  # its foot seen, its top not


def test_the_shadow_of_a_detection_and_the_robots_own_arm_are_no_obstacles():
    """Behind the detected cube the camera cannot see the top, and under an arm left over the
    table neither: the cube's and the arm's, not the scene's."""
    arm = _box("arm", (0.62, -0.2, TOP + 0.2), (0.05, 0.05, 0.05))
    frame = _frame([TABLE_TOP, CUBE, arm])
    own = lambda points: arm.padded(SETTINGS.depth_self_padding).contains(points)  # noqa: E731
    occupancy = table_occupancy([frame], TABLE, DETECTED, SETTINGS, HEIGHT, own=own)
    assert not _covered(occupancy, (0.71, 0.0, TOP + 0.01))  # behind the cube
    under = (0.66, -0.22, TOP + 0.02)  # in the arm's shadow, seen from the camera
    assert not _covered(occupancy, under)
    assert _covered(table_occupancy([frame], TABLE, DETECTED, SETTINGS, HEIGHT), under)


def test_without_the_tables_yaw_only_where_the_top_certainly_is_counts_unseen():
    """The disc that holds the square top at any yaw reaches beyond it (towards the robot,
    under the safe pose); unseen there is perhaps floor, and only its inscribed disc counts."""
    disc = table_disc(np.array([0.95, 0.0]), TOP, 0.913, SETTINGS)
    left = _frame([TABLE_TOP, CUBE], pan=0.6)
    occupancy = table_occupancy([left], disc, DETECTED, SETTINGS, HEIGHT)
    assert _covered(occupancy, (0.65, -0.3, TOP + 0.05))  # within the inscribed disc
    ring = (0.6, -0.45, TOP + 0.05)  # a corner of the square top, or the floor
    assert not _covered(occupancy, ring)
    assert _covered(table_occupancy([left], TABLE, DETECTED, SETTINGS, HEIGHT), ring)
