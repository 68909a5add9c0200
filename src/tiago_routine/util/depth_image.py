"""Depth images as 3-D points (the pinhole model of sensor_msgs/CameraInfo's K). No ROS."""

from __future__ import annotations

import numpy as np


def depth_points(
    depth: np.ndarray, camera_matrix: np.ndarray, stride: int = 1, max_range: float = np.inf
) -> np.ndarray:
    """(N, 3) points in the camera's optical frame (z forward) of every ``stride``-th pixel
    in each direction whose depth is finite and below ``max_range``."""
    z = np.asarray(depth, float)[::stride, ::stride]
    v, u = np.mgrid[0 : depth.shape[0] : stride, 0 : depth.shape[1] : stride]
    valid = np.isfinite(z) & (z > 0) & (z < max_range)
    k = np.asarray(camera_matrix, float).reshape(3, 3)
    x = (u[valid] - k[0, 2]) / k[0, 0] * z[valid]
    y = (v[valid] - k[1, 2]) / k[1, 1] * z[valid]
    return np.column_stack([x, y, z[valid]])


def binned_camera_matrix(
    k: np.ndarray, binning_x: int = 0, binning_y: int = 0, roi_offset: tuple[int, int] = (0, 0)
) -> np.ndarray:
    """The K of the image as published, from camera_info's full-resolution K and its binning
    and region of interest (image_proc's crop_decimate keeps K and sets these, as
    image_geometry's PinholeCameraModel reads them; 0 or 1 means no binning)."""
    k = np.array(k, float).reshape(3, 3)
    bx, by = max(1, binning_x), max(1, binning_y)
    k[0, 2] -= roi_offset[0]
    k[1, 2] -= roi_offset[1]
    k[0] /= bx
    k[1] /= by
    return k
