"""TIAGo's URDF, written once per version of the code that writes it.

roslaunch runs ``scripts/tiago_urdf`` for ``/robot_description`` each time it loads
``sim.launch``; building the model for it takes about a second of CPU (MuJoCo, scipy), and every
rostest and run pays it before any node starts. The URDF depends only on the bridge's modules
and MuJoCo's version, so it is kept under the user's cache directory, keyed by a hash of both,
and rebuilt when either changes. Only the standard library is imported here: a hit costs no
more than reading the file.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import tempfile
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


def cache_dir() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "tiago_routine"


def source_key() -> str:
    """A hash of every module of the bridge and MuJoCo's version: any edit to the description,
    the model builder or the URDF writer changes it."""
    digest = hashlib.sha256(importlib.metadata.version("mujoco").encode())
    for path in sorted(PACKAGE_DIR.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def cached_urdf_xml(directory: Path | None = None) -> str:
    """The URDF from the cache, written there first if this version's is missing."""
    directory = directory or cache_dir()
    path = directory / f"tiago-{source_key()}.urdf"
    try:
        return path.read_text()
    except OSError:
        pass
    from sim_bridge.tiago_urdf import urdf_xml

    text = urdf_xml()
    try:
        directory.mkdir(parents=True, exist_ok=True)
        # Written beside and renamed: a launch reading it meanwhile sees all of it or nothing.
        with tempfile.NamedTemporaryFile("w", dir=directory, suffix=".tmp", delete=False) as f:
            f.write(text)
        os.replace(f.name, path)
    except OSError:
        pass  # a read-only cache: the URDF is still right, only not kept
    return text
