"""Depth images as 3-D points (the pinhole model of sensor_msgs/CameraInfo's K), and a depth
frame placed in a frame of the robot (``DepthFrame``: what tells seen space from unseen). No
ROS."""

from __future__ import annotations

from dataclasses import dataclass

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


@dataclass(frozen=True)
class DepthFrame:
    """A depth image (m along the optical axis; NaN, 0 or inf where nothing returned) with the
    camera matrix of the image as it is, and its optical frame's pose in a frame of the robot:
    a point ``p`` of the optical frame is ``rotation @ p + origin`` there."""

    depth: np.ndarray
    camera_matrix: np.ndarray
    rotation: np.ndarray
    origin: np.ndarray

    def strided(self, stride: int) -> DepthFrame:
        """Every ``stride``-th pixel each way, as a decimated stream (binned_camera_matrix)."""
        if stride <= 1:
            return self
        return DepthFrame(
            self.depth[::stride, ::stride],
            binned_camera_matrix(self.camera_matrix, stride, stride),
            self.rotation,
            self.origin,
        )

    def points(self, max_range: float = np.inf) -> np.ndarray:
        """The valid pixels nearer than ``max_range`` as (N, 3) points in the robot's frame."""
        return depth_points(self.depth, self.camera_matrix, 1, max_range) @ self.rotation.T + (
            self.origin
        )

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For (N, 3) points in the robot's frame: their rows and columns in the image (-1
        where out of it or behind the camera) and their depths along the optical axis."""
        optical = (np.asarray(points, float).reshape(-1, 3) - self.origin) @ self.rotation
        z = optical[:, 2]
        k = np.asarray(self.camera_matrix, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.rint(k[0, 0] * optical[:, 0] / z + k[0, 2])
            v = np.rint(k[1, 1] * optical[:, 1] / z + k[1, 2])
        height, width = self.depth.shape
        inside = (z > 0) & (u >= 0) & (u < width) & (v >= 0) & (v < height)
        row = np.where(inside, v, -1).astype(int)
        column = np.where(inside, u, -1).astype(int)
        return row, column, z
