"""AprilTag textures made in code from OpenCV's tag36h11 dictionary (no image files committed).

A printed tag is its black-bordered code square (``generateImageMarker``) centred on a white
plate, the square covering ``black_fraction`` of the plate's edge (world.md §3: 80 %).
"""

from __future__ import annotations

import cv2
import numpy as np

# Pixels per code cell: tag36h11 is 8 cells across with its black border, so at 80 % the plate
# is 10 cells and its texture 10 * PIXELS_PER_CELL pixels wide.
PIXELS_PER_CELL = 12
TAG_CELLS = 8


def tag_dictionary() -> cv2.aruco.Dictionary:
    return cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)


def tag_plate_image(tag_id: int, black_fraction: float = 0.8) -> np.ndarray:
    """The plate as an RGB uint8 image: the tag upright (as printed), white margin around it."""
    black_px = TAG_CELLS * PIXELS_PER_CELL
    plate_px = round(black_px / black_fraction)
    code = cv2.aruco.generateImageMarker(tag_dictionary(), tag_id, black_px)
    plate = np.full((plate_px, plate_px), 255, np.uint8)
    margin = (plate_px - black_px) // 2
    plate[margin : margin + black_px, margin : margin + black_px] = code
    return cv2.cvtColor(plate, cv2.COLOR_GRAY2RGB)


def png_bytes(image: np.ndarray) -> bytes:
    """Encode an RGB image as PNG bytes (for MjSpec's in-memory assets)."""
    ok, buffer = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError("PNG encoding failed")
    return buffer.tobytes()
