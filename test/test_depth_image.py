"""Depth images to points, and the camera matrix of a binned (decimated) stream."""

import numpy as np
import pytest

from tiago_routine.util.depth_image import binned_camera_matrix, depth_points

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
