"""Homogeneous transforms for the rostest nodes' ground-truth checks."""

import numpy as np
from scipy.spatial.transform import Rotation


def matrix_from(position, quaternion_wxyz) -> np.ndarray:
    """4x4 transform from a position and a (w, x, y, z) quaternion."""
    w, x, y, z = quaternion_wxyz
    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.from_quat([x, y, z, w]).as_matrix()
    matrix[:3, 3] = position
    return matrix
