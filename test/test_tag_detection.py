"""TagDetector on MuJoCo renderings of real scenes, against the simulator's ground truth."""

from __future__ import annotations

import math
import os

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

os.environ.setdefault("MUJOCO_GL", "egl")

from sim_bridge.scenario import load_scenario
from sim_bridge.sensors import CameraRenderer
from sim_bridge.snapshot import place_robot
from sim_bridge.world import build_world
from tiago_routine.operations.tag_detection import (
    BACKENDS,
    TagDetection,
    TagDetector,
    square_object_points,
)

# Views of the pick-up table from its four sides, head tilted as the original (-0.65).
SIDES = ((-0.27, 0.98, -90), (0.27, 0.98, -90), (0.0, -0.98, 90), (0.98, 0.0, 180), (-0.98, 0.0, 0))


def views(seeds):
    """(grey image, K, true tag poses in the optical frame, depth image) per view."""
    for seed in seeds:
        world = build_world(load_scenario(seed=seed))
        data = world.make_data()
        camera = CameraRenderer(world.model)
        table_x, table_y = world.scenario.pick_table
        for dx, dy, yaw in SIDES:
            place_robot(world, data, table_x + dx, table_y + dy, math.radians(yaw), (0.0, -0.65))
            optical = data.body("xtion_rgb_optical_frame")
            rotation = optical.xmat.reshape(3, 3)
            truth = {}
            for tag_id, body in world.object_bodies.items():
                tag = data.body(f"{body}_tag")
                truth[tag_id] = (
                    rotation.T @ (tag.xpos - optical.xpos),
                    rotation.T @ tag.xmat.reshape(3, 3),
                )
            gray = cv2.cvtColor(camera.rgb(data), cv2.COLOR_RGB2GRAY)
            yield gray, camera.intrinsics(), truth, camera.depth(data)
        camera.close()


@pytest.fixture(scope="module")
def rendered():
    return list(views([None, 1, 2]))


@pytest.fixture(scope="module", params=BACKENDS)
def detector(request):
    from tiago_routine.models.object_catalog import load_catalog

    return TagDetector({s.id: s.tag_size for s in load_catalog().specs}, backend=request.param)


def test_poses_match_ground_truth(rendered, detector):
    """As the node runs it: PnP on the decoded corners, the range from the depth image."""
    errors, angles, seen = [], [], set()
    for gray, camera_matrix, truth, depth in rendered:
        detections, unknown = detector.detect(gray, camera_matrix)
        assert not unknown
        for detection in detections:
            detection = TagDetector.refine_with_depth(detection, depth, camera_matrix)
            position, rotation = truth[detection.tag_id]
            errors.append(np.linalg.norm(detection.position - position))
            angles.append(
                np.degrees(Rotation.from_matrix(rotation.T @ detection.rotation).magnitude())
            )
            seen.add(detection.tag_id)
    assert seen == set(range(1, 8)), f"ids never decoded: {set(range(1, 8)) - seen}"
    assert len(errors) >= 25
    assert np.mean(errors) < 0.0025, f"mean position error {np.mean(errors) * 1000:.1f} mm"
    assert np.max(errors) < 0.006, f"max position error {np.max(errors) * 1000:.1f} mm"
    assert np.median(angles) < 3.0, f"median rotation error {np.median(angles):.1f} deg"


def test_the_triangle_tag_comes_out_tilted(rendered, detector):
    tilts = []
    for gray, camera_matrix, truth, _ in rendered:
        for detection in detector.detect(gray, camera_matrix)[0]:
            if detection.tag_id == 2:
                _, rotation = truth[2]
                # Angle between the detected and the true face normal (both tilted 45 degrees).
                tilts.append(
                    np.degrees(np.arccos(np.clip(detection.rotation[:, 2] @ rotation[:, 2], -1, 1)))
                )
    assert tilts, "the triangle's tag was never decoded"
    assert np.median(tilts) < 5.0


def test_unknown_ids_are_reported_not_posed(rendered):
    detector = TagDetector({4: 0.052})  # only obstacle 4 has a size
    found_unknown = False
    for gray, camera_matrix, _, _ in rendered:
        detections, unknown = detector.detect(gray, camera_matrix)
        assert all(d.tag_id == 4 for d in detections)
        found_unknown |= bool(unknown)
    assert found_unknown


def test_object_points_and_bad_input():
    points = square_object_points(0.052)
    assert points[0].tolist() == [-0.026, 0.026, 0.0]  # top-left, y up
    assert points[2].tolist() == [0.026, -0.026, 0.0]
    with pytest.raises(ValueError, match="grey image"):
        TagDetector({}).detect(np.zeros((4, 4, 3), np.uint8), np.eye(3))
    with pytest.raises(ValueError, match="upscale"):
        TagDetector({}, upscale=0.5)
    assert TagDetector({}).detect(np.zeros((48, 64), np.uint8), np.eye(3)) == ([], [])


def test_depth_refinement_tightens_the_range():
    world = build_world(load_scenario(seed=7))
    data = world.make_data()
    camera = CameraRenderer(world.model)
    detector = TagDetector({s.id: s.tag_size for s in world.catalog.specs})
    intrinsics = camera.intrinsics()
    table_x, table_y = world.scenario.pick_table
    plain, refined = [], []
    for dx, dy, yaw in SIDES:
        place_robot(world, data, table_x + dx, table_y + dy, math.radians(yaw), (0.0, -0.65))
        depth = camera.depth(data)
        gray = cv2.cvtColor(camera.rgb(data), cv2.COLOR_RGB2GRAY)
        optical = data.body("xtion_rgb_optical_frame")
        rotation = optical.xmat.reshape(3, 3)
        for detection in detector.detect(gray, intrinsics)[0]:
            tag = data.body(f"{world.object_bodies[detection.tag_id]}_tag")
            truth = rotation.T @ (tag.xpos - optical.xpos)
            plain.append(np.linalg.norm(detection.position - truth))
            better = TagDetector.refine_with_depth(detection, depth, intrinsics)
            refined.append(np.linalg.norm(better.position - truth))
    camera.close()
    assert plain and max(refined) < 0.005, f"max {max(refined) * 1000:.1f} mm with depth"
    assert np.mean(refined) <= np.mean(plain) + 1e-4
    # No valid depth (all NaN): the detection is returned unchanged.
    no_depth = np.full((480, 640), np.nan)
    assert TagDetector.refine_with_depth(better, no_depth, intrinsics) == better


def test_the_depth_picks_the_right_one_of_the_two_square_poses():
    """A slanted small tag's two PnP poses can have reprojection errors a few per cent apart
    (scene 4's red cube: 0.098 against 0.100 px, the better one tilted 75 degrees off, and the
    grasp closed on the cube's corners). The depth plane over the tag decides."""
    camera_matrix = np.array([[520.0, 0.0, 320.0], [0.0, 520.0, 240.0], [0.0, 0.0, 1.0]])
    position = np.array([0.05, 0.1, 0.8])
    true = Rotation.from_euler("x", 140, degrees=True).as_matrix()  # a table top, from above
    wrong = Rotation.from_euler("x", 205, degrees=True).as_matrix()
    corners = (camera_matrix @ (position + square_object_points(0.052) @ true.T).T).T
    corners = corners[:, :2] / corners[:, 2:]
    v, u = np.mgrid[0:480, 0:640]
    rays = np.stack([(u - 320.0) / 520.0, (v - 240.0) / 520.0, np.ones_like(u, float)], axis=-1)
    normal = true[:, 2]
    depth = (normal @ position) / (rays @ normal)  # the tag's plane, as z-depth
    detection = TagDetection(3, 0.052, corners, position, wrong, 0.098, (position, true))
    chosen = TagDetector.refine_with_depth(detection, depth, camera_matrix)
    assert np.allclose(chosen.rotation, true)
    assert np.allclose(chosen.position, position, atol=1e-3)
    # The right one chosen first stays.
    kept = TagDetection(3, 0.052, corners, position, true, 0.098, (position, wrong))
    assert np.allclose(TagDetector.refine_with_depth(kept, depth, camera_matrix).rotation, true)
