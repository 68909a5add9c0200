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
from tiago_routine.operations.tag_detection import BACKENDS, TagDetector, square_object_points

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
            detection = TagDetector.refine_with_depth(detection, depth)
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
    table_x, table_y = world.scenario.pick_table
    plain, refined = [], []
    for dx, dy, yaw in SIDES:
        place_robot(world, data, table_x + dx, table_y + dy, math.radians(yaw), (0.0, -0.65))
        depth = camera.depth(data)
        gray = cv2.cvtColor(camera.rgb(data), cv2.COLOR_RGB2GRAY)
        optical = data.body("xtion_rgb_optical_frame")
        rotation = optical.xmat.reshape(3, 3)
        for detection in detector.detect(gray, camera.intrinsics())[0]:
            tag = data.body(f"{world.object_bodies[detection.tag_id]}_tag")
            truth = rotation.T @ (tag.xpos - optical.xpos)
            plain.append(np.linalg.norm(detection.position - truth))
            better = TagDetector.refine_with_depth(detection, depth)
            refined.append(np.linalg.norm(better.position - truth))
    camera.close()
    assert plain and max(refined) < 0.005, f"max {max(refined) * 1000:.1f} mm with depth"
    assert np.mean(refined) <= np.mean(plain) + 1e-4
    # No valid depth (all NaN): the detection is returned unchanged.
    assert TagDetector.refine_with_depth(better, np.full((480, 640), np.nan)) == better
