"""Pairing each colour image with the depth frame rendered with it. No ROS.

The camera's colour and depth images share a stamp but arrive on their own connections, either
first, and under load one stream can run a second behind the other. A tag's range from PnP
alone can be a centimetre off at a metre (perception.md), so an image whose depth frame is
known to be missing is better skipped than used: its pair is missing when depth frames newer
than it have arrived without it (evicted, or never rendered: the depth subscription connects
after the colour one). Only a depth stream that is down lets an image stand alone.
"""

from __future__ import annotations

import enum
from typing import Any

DEPTH_FRAMES_KEPT = 16  # the depth frames kept by stamp: ~1.6 s of a 10 Hz camera
DEPTH_DOWN_S = 2.0  # sim s of images with no depth frame at all: the depth stream is down


class Pairing(enum.Enum):
    FOUND = "found"  # the depth frame of the image's stamp
    WAIT = "wait"  # none yet, and none newer: it may still come
    MISSED = "missed"  # newer depth frames came without it: it will not
    DOWN = "down"  # no depth frame for DEPTH_DOWN_S: use the image without one


class DepthFrames:
    """The latest depth frames by stamp (seconds), and where an image's stamp stands."""

    def __init__(self, kept: int = DEPTH_FRAMES_KEPT, down_after: float = DEPTH_DOWN_S) -> None:
        self.kept = kept
        self.down_after = down_after
        self._frames: dict[float, Any] = {}
        self._since: float | None = None  # the newest depth stamp, or when listening began

    def listen_from(self, stamp: float) -> None:
        """The depth subscription (re)starts at sim time ``stamp``: forget the old frames and
        give the stream DEPTH_DOWN_S to deliver its first."""
        self._frames.clear()
        self._since = stamp

    def add(self, stamp: float, frame: Any) -> None:
        self._frames[stamp] = frame
        while len(self._frames) > self.kept:
            del self._frames[min(self._frames)]
        self._since = stamp if self._since is None else max(self._since, stamp)

    def pair(self, stamp: float) -> tuple[Pairing, Any]:
        """The depth frame of an image of ``stamp``, or why there is none."""
        if stamp in self._frames:
            return Pairing.FOUND, self._frames[stamp]
        if any(s > stamp for s in self._frames):
            return Pairing.MISSED, None
        if self._since is None or stamp - self._since > self.down_after:
            return Pairing.DOWN, None
        return Pairing.WAIT, None
