"""The catalogue of objects and obstacles (``config/objects.yaml``): ids, shapes and tags.

One source of truth for what each AprilTag id stands for; the simulator builds the bodies from
it, perception turns tag poses into object centres with it, manipulation grasps by it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from tiago_routine.errors import ConfigError
from tiago_routine.util.paths import config_file

ROLES = ("object", "obstacle")
# The dimensions each shape needs, by name.
SHAPE_DIMENSIONS = {
    "hexagonal_prism": ("circumradius", "height"),
    "triangular_prism": ("base", "height", "length"),
    "box": ("size",),
}
TAG_FACES = ("top", "slope")


@dataclass(frozen=True)
class ObjectSpec:
    """One tagged body on the pick-up table."""

    id: int
    name: str
    role: str
    colour: str
    shape: str
    mass: float
    tag_size: float
    tag_face: str
    dimensions: dict = field(default_factory=dict)

    @property
    def is_pickable(self) -> bool:
        return self.role == "object"

    @property
    def height(self) -> float:
        """Extent along the object's vertical axis (its frame is at its bounding box's centre)."""
        dims = self.dimensions
        return float(dims["size"][2]) if self.shape == "box" else float(dims["height"])

    def tag_pose(self, plate_thickness: float) -> tuple[list[float], list[float]]:
        """Pose (position, (w, x, y, z)) of the tag frame in the object's frame.

        The tag frame (apriltag_ros' convention) lies on the printed surface, x to the tag's
        right, y up as printed, z out of the face. On a top face the print's up is the
        object's +y; on the triangle's -y flank it is up the slope (+45 degrees about x).
        Prisms: hexagons have a vertex on +x; the triangle is extruded along x with its
        flanks facing -y and +y.
        """
        if self.tag_face == "top":
            return [0.0, 0.0, self.height / 2 + plate_thickness], [1.0, 0.0, 0.0, 0.0]
        base = float(self.dimensions["base"])
        # The -y flank runs from (y -base/2, z -h/2) to (0, +h/2): its middle is (-base/4, 0).
        normal = (-math.sqrt(0.5), math.sqrt(0.5))  # (y, z) of the flank's outward normal
        half = math.radians(45.0) / 2
        return (
            [0.0, -base / 4 + plate_thickness * normal[0], plate_thickness * normal[1]],
            [math.cos(half), math.sin(half), 0.0, 0.0],
        )


@dataclass(frozen=True)
class ObjectCatalog:
    """All tagged bodies, by id, plus the tag family's printing facts."""

    specs: tuple[ObjectSpec, ...]
    tag_family: str
    tag_black_fraction: float
    tag_plate_thickness: float = 0.001

    def tag_pose(self, tag_id: int) -> tuple[list[float], list[float]]:
        """The tag frame of ``tag_id`` in its object's frame (see ObjectSpec.tag_pose)."""
        return self[tag_id].tag_pose(self.tag_plate_thickness)

    def __getitem__(self, tag_id: int) -> ObjectSpec:
        for spec in self.specs:
            if spec.id == tag_id:
                return spec
        raise KeyError(f"unknown tag id {tag_id}; known ids: {self.ids}")

    def __contains__(self, tag_id: object) -> bool:
        return any(spec.id == tag_id for spec in self.specs)

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(spec.id for spec in self.specs)

    @property
    def pickable_ids(self) -> tuple[int, ...]:
        return tuple(spec.id for spec in self.specs if spec.is_pickable)

    def by_name(self, name: str) -> ObjectSpec:
        for spec in self.specs:
            if spec.name == name:
                return spec
        raise KeyError(f"unknown object name {name!r}; known: {[s.name for s in self.specs]}")


def _parse_spec(entry: dict, where: str) -> ObjectSpec:
    required = ("id", "name", "role", "colour", "shape", "mass", "tag_size", "tag_face")
    missing = [key for key in required if key not in entry]
    if missing:
        raise ConfigError(f"{where}: missing field(s) {missing}")
    if entry["role"] not in ROLES:
        raise ConfigError(f"{where}: role {entry['role']!r} is not one of {ROLES}")
    if entry["shape"] not in SHAPE_DIMENSIONS:
        raise ConfigError(
            f"{where}: shape {entry['shape']!r} is not one of {tuple(SHAPE_DIMENSIONS)}"
        )
    if entry["tag_face"] not in TAG_FACES:
        raise ConfigError(f"{where}: tag_face {entry['tag_face']!r} is not one of {TAG_FACES}")
    needed = SHAPE_DIMENSIONS[entry["shape"]]
    absent = [key for key in needed if key not in entry]
    if absent:
        raise ConfigError(f"{where}: a {entry['shape']} needs {absent}")
    for key in ("mass", "tag_size"):
        if not float(entry[key]) > 0:
            raise ConfigError(f"{where}: {key} must be positive, got {entry[key]!r}")
    return ObjectSpec(
        id=int(entry["id"]),
        name=str(entry["name"]),
        role=entry["role"],
        colour=str(entry["colour"]),
        shape=entry["shape"],
        mass=float(entry["mass"]),
        tag_size=float(entry["tag_size"]),
        tag_face=entry["tag_face"],
        dimensions={key: entry[key] for key in needed},
    )


def load_catalog(path: Path | str | None = None) -> ObjectCatalog:
    """Read and check the catalogue; raises ConfigError naming the offending entry."""
    path = Path(path) if path is not None else config_file("objects.yaml")
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict) or "objects" not in data:
        raise ConfigError(f"{path}: expected a mapping with an 'objects' list")
    specs = tuple(
        _parse_spec(entry, f"{path.name}: objects[{index}]")
        for index, entry in enumerate(data["objects"])
    )
    ids = [spec.id for spec in specs]
    duplicates = sorted({i for i in ids if ids.count(i) > 1})
    if duplicates:
        raise ConfigError(f"{path.name}: duplicate ids {duplicates}")
    return ObjectCatalog(
        specs=specs,
        tag_family=str(data.get("tag_family", "tag36h11")),
        tag_black_fraction=float(data.get("tag_black_fraction", 0.8)),
        tag_plate_thickness=float(data.get("tag_plate_thickness", 0.001)),
    )
