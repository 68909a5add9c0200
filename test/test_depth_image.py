"""Depth images to points, and the camera matrix of a binned (decimated) stream."""

import numpy as np
import pytest

from tiago_routine.util.depth_image import DepthFrame, binned_camera_matrix, depth_points

K = np.array([[554.3, 0.0, 319.5], [0.0, 554.3, 239.5], [0.0, 0.0, 1.0]])


def test_depth_points_back_project_each_pixel_through_k():
    depth = np.full((480, 640), 2.0, np.float32)
    depth[0, 0], depth[0, 4] = np.nan, 9.0  # no reading; beyond the range
    points = depth_points(depth, K, stride=4, max_range=5.0)
    assert len(points) == 120 * 160 - 2
    assert np.allclose(points[:, 2], 2.0)
    corner = points[0]  # pixel (row 0, column 8): the first valid one at stride 4
    assert corner[:2] == pytest.approx([(8 - 319.5) / 554.3 * 2.0, -239.5 / 554.3 * 2.0])


def test_a_decimated_stream_through_its_binned_k_gives_the_full_streams_points():
    """crop_decimate keeps every 4th pixel and K, and sets binning 4: through the binned K
    its pixel (i, j) is the full image's pixel (4 i, 4 j)."""
    u = np.mgrid[0:480, 0:640][1]
    full = 2.0 + 0.002 * u  # a slanted plane
    binned = binned_camera_matrix(K, 4, 4)
    assert binned[0, 0] == pytest.approx(K[0, 0] / 4) and binned[0, 2] == pytest.approx(79.875)
    assert np.allclose(depth_points(full[::4, ::4], binned), depth_points(full, K, stride=4))


def test_no_binning_and_a_region_of_interest():
    assert np.array_equal(binned_camera_matrix(K, 0, 0), K)
    cropped = binned_camera_matrix(K, 1, 1, roi_offset=(100, 50))
    assert cropped[0, 2] == pytest.approx(219.5) and cropped[1, 2] == pytest.approx(189.5)


def test_a_depth_frame_projects_its_own_points_back_to_their_pixels():
    """DepthFrame: the points of its pixels, placed by its pose, project back onto the same
    pixels at the same depths, at full resolution and strided; out of the image is -1."""
    depth = np.full((480, 640), 2.0, np.float32)
    depth[0, 0] = np.nan  # nothing returned there
    turn = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # optical in base
    frame = DepthFrame(depth, K, turn, np.array([0.1, 0.0, 1.2]))
    for each in (frame, frame.strided(4)):
        points = each.points()
        rows, columns = np.mgrid[0 : each.depth.shape[0], 0 : each.depth.shape[1]]
        valid = np.isfinite(each.depth)
        assert len(points) == valid.sum()
        row, column, z = each.project(points)
        assert np.array_equal(row, rows[valid]) and np.array_equal(column, columns[valid])
        assert np.allclose(z, 2.0)
    ahead = frame.points()[0]
    behind = 2 * frame.origin - ahead  # the camera's back
    row, column, _ = frame.project(np.array([ahead, behind, [0.1, 50.0, 1.2]]))
    assert row[0] >= 0 and list(row[1:]) == [-1, -1] and list(column[1:]) == [-1, -1]
