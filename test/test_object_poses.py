"""Tag pose -> object centre for each shape, multi-frame fusion, id classification (no ROS)."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.operations.head_pointing import HeadPointing, HeadPointingError
from tiago_routine.operations.object_poses import (
    TagObservation,
    detect_objects,
    fuse,
    object_from_tag,
)

CATALOG = load_catalog()


def _tag_of(tag_id, centre, yaw):
    """The tag observation a body at ``centre`` turned by ``yaw`` would give (forward model)."""
    offset, (w, x, y, z) = CATALOG.tag_pose(tag_id)
    body = Rotation.from_euler("z", yaw).as_matrix()
    tag_rotation = body @ Rotation.from_quat([x, y, z, w]).as_matrix()
    return TagObservation(tag_id, np.asarray(centre) + body @ np.asarray(offset), tag_rotation)


@pytest.mark.parametrize("tag_id", [1, 2, 3, 4])
@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.5])
def test_object_centre_from_its_tag(tag_id, yaw):
    centre = np.array([0.6, -0.1, 0.8])
    pose = object_from_tag(_tag_of(tag_id, centre, yaw), CATALOG)
    assert pose.position == pytest.approx(centre, abs=1e-9)
    expected = Rotation.from_euler("z", yaw).as_matrix()
    assert pose.rotation == pytest.approx(expected, abs=1e-9)


def test_the_triangle_tag_is_on_its_sloped_face():
    offset, quaternion = CATALOG.tag_pose(2)
    w, x, y, z = quaternion
    rotation = Rotation.from_quat([x, y, z, w]).as_matrix()
    spec = CATALOG[2]
    # Out of the -y flank, tilted 45 degrees; the print's up runs up the slope.
    assert rotation[:, 2] == pytest.approx([0.0, -math.sqrt(0.5), math.sqrt(0.5)])
    assert rotation[:, 1] == pytest.approx([0.0, math.sqrt(0.5), math.sqrt(0.5)])
    # The tag's centre lies on the flank (plus the plate): y = -base/4 at mid-height.
    assert offset[1] == pytest.approx(-spec.dimensions["base"] / 4, abs=0.002)
    assert CATALOG.tag_pose(3)[0][2] == pytest.approx(0.025 + CATALOG.tag_plate_thickness)


def test_fusion_takes_the_median_and_rejects_an_outlier():
    rng = np.random.default_rng(0)
    truth = _tag_of(4, [0.7, 0.0, 0.9], 0.3)
    frames = []
    for _ in range(7):
        noisy = Rotation.from_rotvec(rng.normal(0, 0.01, 3)).as_matrix() @ truth.rotation
        frames.append(TagObservation(4, truth.position + rng.normal(0, 0.002, 3), noisy))
    frames.append(
        TagObservation(4, truth.position + np.array([0.2, 0.0, 0.0]), truth.rotation)
    )  # outlier
    fused = fuse(frames)[4]
    assert np.linalg.norm(fused.position - truth.position) < 0.003
    angle = Rotation.from_matrix(truth.rotation.T @ fused.rotation).magnitude()
    assert math.degrees(angle) < 1.5


def test_classification_by_id_and_frame_counts():
    frames = [
        [_tag_of(3, [0.6, 0.1, 0.8], 0.0), _tag_of(4, [0.6, -0.1, 0.9], 0.0)],
        [_tag_of(3, [0.6, 0.1, 0.8], 0.0), TagObservation(42, np.zeros(3), np.eye(3))],
    ]
    objects, obstacles = detect_objects(frames, CATALOG)
    assert [p.tag_id for p in objects] == [3] and objects[0].frames == 2
    assert [p.tag_id for p in obstacles] == [4] and obstacles[0].frames == 1


def test_head_pointing_aims_the_camera():
    import mujoco

    from sim_bridge.tiago import robot_description_xml

    pointing = HeadPointing(mujoco.MjModel.from_xml_string(robot_description_xml()))
    # straight ahead to within a rounding error (a point of base_footprint through tf) too
    for target in ([0.9, 0.0, -0.45], [0.682, 1e-9, -0.263], [0.8, 0.5, -0.3], [1.5, -0.6, 0.2]):
        pan, tilt = pointing.look_at(np.array(target))
        assert pointing.aim_error(pan, tilt, np.array(target)) < math.radians(0.5)
    pan, tilt = pointing.look_at(np.array([0.9, 0.0, -0.45]))
    assert pan == pytest.approx(0.0, abs=0.05) and tilt < -0.3  # straight ahead, looking down
    with pytest.raises(HeadPointingError, match="cannot look at"):
        pointing.look_at(np.array([-1.0, 0.0, 0.0]))  # behind the head
    # A delivery table 0.7 m ahead, seen in a run: just below the tilt limit. Exactly: no;
    # within the tables detector's tolerance (it need only be in view): yes, at the limit.
    near_table = np.array([0.708, 0.0, -0.688])
    with pytest.raises(HeadPointingError, match=r"1\.5 deg off"):
        pointing.look_at(near_table)
    pan, tilt = pointing.look_at(near_table, tolerance=math.radians(10))
    assert tilt == pytest.approx(pointing.limits[1, 0], abs=0.01)


def test_a_tilted_tag_on_an_upright_body_still_gives_its_centre():
    centre = np.array([0.6, -0.1, 0.8])
    tag = _tag_of(3, centre, 0.4)
    tilted = Rotation.from_euler("y", 0.5).as_matrix() @ tag.rotation  # a PnP flip-ish error
    wrong = TagObservation(3, tag.position, tilted)
    assert np.linalg.norm(object_from_tag(wrong, CATALOG).position - centre) < 1e-3
    assert (
        np.linalg.norm(object_from_tag(wrong, CATALOG, assume_upright=False).position - centre)
        > 0.01
    )
