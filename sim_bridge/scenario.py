"""Scenarios: where everything stands in a scene, loaded from YAML or drawn from a seed.

A scenario file (``config/scenarios/*.yaml``) gives the robot's start pose, the pick-up table,
the cones, the delivery tables and their colours, each tagged body's pose, the human node's
seed or order, sensor noise and odometry drift. ``seed: N`` in a file (or ``randomize``) draws
a randomized scene from it: the objects re-placed on the table top, the delivery tables moved
within the delivery half of the room with their colours permuted, the robot's start jittered.

Only the simulator, the map server and the tests' ground truth may read a scenario.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml

from tiago_routine.errors import ConfigError
from tiago_routine.models.object_catalog import ObjectCatalog, ObjectSpec, load_catalog
from tiago_routine.util.paths import config_file

SCENARIO_DIR = config_file("room.yaml").parent / "scenarios"

# Randomization rules (issue: gaps >= 3 cm, objects reachable from a side of the table).
OBJECT_GAP = 0.03  # free space between two footprints on the table
TABLE_EDGE_MARGIN = 0.02  # a footprint stays this far inside the table top
REACH_FROM_EDGE = 0.20  # a pickable object's centre lies within this of its nearest edge
APPROACH_LANE_HALF_WIDTH = 0.07  # no obstacle between a pickable object and its nearest edge
TABLE_SURFACE_GAP = 0.8  # between delivery tables (and cones): room for the robot to pass
TABLE_WALL_CLEARANCE = 0.6  # from a delivery table's surface to a wall's surface
START_JITTER_XY, START_JITTER_YAW = 0.05, math.radians(3.0)
TRIANGLE_TAG_YAW_JITTER = math.radians(20.0)
MAX_DRAWS = 20000


class ScenarioError(ConfigError):
    """A scenario is malformed or physically impossible; the message names the entry."""


@dataclass(frozen=True)
class Pose2D:
    x: float
    y: float
    yaw: float = 0.0  # rad


@dataclass(frozen=True)
class PlacedObject:
    id: int
    x: float
    y: float
    yaw: float = 0.0


@dataclass(frozen=True)
class DeliveryTable:
    colour: str
    x: float
    y: float


@dataclass(frozen=True)
class Room:
    """The fixed room: walls (the map) and the furniture's sizes (config/room.yaml)."""

    walls: dict[str, tuple[float, float, float, float]]
    wall_thickness: float
    wall_height: float
    pick_table: dict
    delivery_table: dict
    cone: dict
    delivery_area: dict

    @property
    def table_half(self) -> float:
        return self.pick_table["top_size"][0] / 2.0

    def wall_clearance(self, x: float, y: float) -> float:
        """Distance from (x, y) to the nearest wall surface."""
        point = np.array([x, y])
        best = math.inf
        for x1, y1, x2, y2 in self.walls.values():
            a, b = np.array([x1, y1]), np.array([x2, y2])
            t = np.clip(np.dot(point - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
            best = min(best, float(np.linalg.norm(point - (a + t * (b - a)))))
        return best - self.wall_thickness / 2.0


@dataclass(frozen=True)
class Scenario:
    name: str
    robot: Pose2D
    pick_table: tuple[float, float]
    cones: tuple[tuple[float, float], ...]
    delivery_tables: tuple[DeliveryTable, ...]
    objects: tuple[PlacedObject, ...]
    human_seed: int | None = None
    human_order: tuple[int, ...] | None = None
    laser_noise_stddev: float = 0.01
    camera: bool = True
    slipping_grasps: int = 0  # a fault: this many first attaches do not hold (the object slips)
    odometry: dict = field(default_factory=dict)
    seed: int | None = None

    def object(self, tag_id: int) -> PlacedObject:
        for placed in self.objects:
            if placed.id == tag_id:
                return placed
        raise KeyError(f"no object with id {tag_id} in scenario {self.name!r}")

    def table_of(self, colour: str) -> DeliveryTable:
        for table in self.delivery_tables:
            if table.colour == colour:
                return table
        raise KeyError(f"no {colour} delivery table in scenario {self.name!r}")


def load_room(path: Path | str | None = None) -> Room:
    path = Path(path) if path is not None else config_file("room.yaml")
    data = yaml.safe_load(path.read_text())
    if float(data["pick_table"]["yaw"]) != 0.0:  # world.py and the placement rules assume it
        raise ScenarioError(f"{path}: the pick-up table must stand square to the map (yaw 0)")
    return Room(
        walls={name: tuple(float(v) for v in seg) for name, seg in data["walls"].items()},
        wall_thickness=float(data["wall_thickness"]),
        wall_height=float(data["wall_height"]),
        pick_table=data["pick_table"],
        delivery_table=data["delivery_table"],
        cone=data["cone"],
        delivery_area=data["delivery_area"],
    )


def footprint_radius(spec: ObjectSpec) -> float:
    """Radius of the circle that covers a body's footprint on the table, at any yaw."""
    dims = spec.dimensions
    if spec.shape == "hexagonal_prism":
        return float(dims["circumradius"])
    if spec.shape == "box":
        return math.hypot(dims["size"][0], dims["size"][1]) / 2.0
    return math.hypot(dims["base"], dims["length"]) / 2.0


def _need(entry: dict, keys: tuple[str, ...], where: str) -> None:
    if not isinstance(entry, dict):
        raise ScenarioError(f"{where}: expected a mapping, got {entry!r}")
    missing = [key for key in keys if key not in entry]
    if missing:
        raise ScenarioError(f"{where}: missing field(s) {missing}")


def parse_scenario(data: dict, name: str = "scenario") -> Scenario:
    """Build a Scenario from its YAML mapping (without checking it; see ``validate``)."""
    _need(data, ("robot", "pick_table", "delivery_tables", "objects"), name)
    _need(data["robot"], ("x", "y"), f"{name}: robot")
    _need(data["pick_table"], ("x", "y"), f"{name}: pick_table")
    tables = []
    for index, entry in enumerate(data["delivery_tables"]):
        _need(entry, ("colour", "x", "y"), f"{name}: delivery_tables[{index}]")
        tables.append(DeliveryTable(str(entry["colour"]), float(entry["x"]), float(entry["y"])))
    objects = []
    for index, entry in enumerate(data["objects"]):
        _need(entry, ("id", "x", "y"), f"{name}: objects[{index}]")
        objects.append(
            PlacedObject(
                int(entry["id"]),
                float(entry["x"]),
                float(entry["y"]),
                math.radians(float(entry.get("yaw_deg", 0.0))),
            )
        )
    human = data.get("human") or {}
    sensors = data.get("sensors") or {}
    order = human.get("order")
    return Scenario(
        name=str(data.get("name", name)),
        robot=Pose2D(
            float(data["robot"]["x"]),
            float(data["robot"]["y"]),
            math.radians(float(data["robot"].get("yaw_deg", 0.0))),
        ),
        pick_table=(float(data["pick_table"]["x"]), float(data["pick_table"]["y"])),
        cones=tuple((float(c["x"]), float(c["y"])) for c in data.get("cones", [])),
        delivery_tables=tuple(tables),
        objects=tuple(objects),
        human_seed=None if human.get("seed") is None else int(human["seed"]),
        human_order=None if order is None else tuple(int(i) for i in order),
        laser_noise_stddev=float(sensors.get("laser_noise_stddev", 0.01)),
        camera=bool(sensors.get("camera", True)),
        slipping_grasps=int((data.get("faults") or {}).get("slipping_grasps", 0)),
        odometry=dict(data.get("odometry") or {}),
        seed=None if data.get("seed") is None else int(data["seed"]),
    )


def validate(scenario: Scenario, catalog: ObjectCatalog, room: Room) -> None:
    """Raise ScenarioError naming the first entry that is unknown, missing or impossible."""
    where = f"scenario {scenario.name!r}"
    ids = [placed.id for placed in scenario.objects]
    for placed in scenario.objects:
        if placed.id not in catalog:
            raise ScenarioError(f"{where}: object id {placed.id} is not one of {catalog.ids}")
    duplicates = sorted({i for i in ids if ids.count(i) > 1})
    if duplicates:
        raise ScenarioError(f"{where}: object ids {duplicates} appear more than once")
    missing = sorted(set(catalog.pickable_ids) - set(ids))
    if missing:
        raise ScenarioError(f"{where}: the objects {missing} to deliver are missing")
    colours = sorted(catalog[i].colour for i in catalog.pickable_ids)
    for table in scenario.delivery_tables:
        if table.colour not in colours:
            raise ScenarioError(
                f"{where}: delivery table colour {table.colour!r} is not one of {colours}"
            )
    if sorted(t.colour for t in scenario.delivery_tables) != colours:
        raise ScenarioError(
            f"{where}: needs one delivery table of each colour {colours}, got "
            f"{[t.colour for t in scenario.delivery_tables]}"
        )
    table_x, table_y = scenario.pick_table
    half = room.table_half
    for placed in scenario.objects:
        radius = footprint_radius(catalog[placed.id])
        if abs(placed.x - table_x) + radius > half or abs(placed.y - table_y) + radius > half:
            raise ScenarioError(
                f"{where}: object {placed.id} ({catalog[placed.id].name}) at "
                f"({placed.x:.3f}, {placed.y:.3f}) is not on the pick-up table"
            )
    for i, first in enumerate(scenario.objects):
        for second in scenario.objects[i + 1 :]:
            gap = (
                math.hypot(first.x - second.x, first.y - second.y)
                - footprint_radius(catalog[first.id])
                - footprint_radius(catalog[second.id])
            )
            if gap < 0.0:
                raise ScenarioError(
                    f"{where}: objects {first.id} and {second.id} overlap ({-gap * 1000:.0f} mm)"
                )
    radius = room.delivery_table["radius"]
    for table in scenario.delivery_tables:
        if room.wall_clearance(table.x, table.y) < radius:
            raise ScenarioError(
                f"{where}: the {table.colour} delivery table at "
                f"({table.x:.2f}, {table.y:.2f}) is inside a wall"
            )


def load_scenario(path: Path | str | None = None, seed: int | None = None) -> Scenario:
    """Load and check a scenario file (default: default.yaml); a seed randomizes it."""
    path = Path(path) if path is not None else SCENARIO_DIR / "default.yaml"
    if not path.is_file():
        candidate = SCENARIO_DIR / f"{path}.yaml" if path.suffix == "" else SCENARIO_DIR / path
        if not candidate.is_file():
            known = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
            raise ScenarioError(f"no scenario file {str(path)!r}; known scenarios: {known}")
        path = candidate
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise ScenarioError(f"{path.name}: not valid YAML: {error}") from None
    scenario = parse_scenario(data if isinstance(data, dict) else {}, path.stem)
    catalog, room = load_catalog(), load_room()
    validate(scenario, catalog, room)
    seed = scenario.seed if seed is None else seed
    if seed is not None:
        scenario = randomize(scenario, seed, catalog, room)
    return scenario


def _nearest_edge(dx: float, dy: float, half: float) -> tuple[float, float]:
    """Unit outward normal of the table edge nearest to the offset (dx, dy) from its centre."""
    if half - abs(dx) < half - abs(dy):
        return (math.copysign(1.0, dx), 0.0)
    return (0.0, math.copysign(1.0, dy))


def _in_lane(
    obj: tuple[float, float],
    normal: tuple[float, float],
    other: tuple[float, float],
    other_radius: float,
) -> bool:
    """Whether ``other`` blocks the straight lane from ``obj`` out to its nearest edge."""
    rel = np.subtract(other, obj)
    along = float(np.dot(rel, normal))
    across = abs(float(normal[0] * rel[1] - normal[1] * rel[0]))
    return along > 0.0 and across < APPROACH_LANE_HALF_WIDTH + other_radius


def randomize(
    base: Scenario, seed: int, catalog: ObjectCatalog | None = None, room: Room | None = None
) -> Scenario:
    """Draw a randomized scene from ``base`` with a seeded generator (same seed, same scene)."""
    catalog = catalog or load_catalog()
    room = room or load_room()
    rng = np.random.default_rng(seed)
    table_x, table_y = base.pick_table
    half = room.table_half

    for _attempt in range(100):
        placed: list[PlacedObject] = []
        lanes: list[tuple[tuple[float, float], tuple[float, float]]] = []
        # Pickable objects first: they need an edge within reach and a free lane to it.
        order = sorted(base.objects, key=lambda p: not catalog[p.id].is_pickable)
        for original in order:
            spec = catalog[original.id]
            radius = footprint_radius(spec)
            limit = half - radius - TABLE_EDGE_MARGIN
            for _ in range(MAX_DRAWS):
                dx, dy = rng.uniform(-limit, limit, size=2)
                normal = _nearest_edge(dx, dy, half)
                edge_distance = half - max(abs(dx), abs(dy))
                if spec.is_pickable and edge_distance > REACH_FROM_EDGE:
                    continue
                x, y = table_x + dx, table_y + dy
                clear = all(
                    math.hypot(x - p.x, y - p.y)
                    >= radius + footprint_radius(catalog[p.id]) + OBJECT_GAP
                    for p in placed
                )
                if not clear:
                    continue
                if not spec.is_pickable and any(_in_lane(o, n, (x, y), radius) for o, n in lanes):
                    continue
                break
            else:
                break  # no room for this body: start the whole table again
            if spec.shape == "triangular_prism":
                # The sloped tag faces the nearest edge (body -y outwards), within a jitter.
                yaw = math.atan2(normal[1], normal[0]) + math.pi / 2
                yaw += rng.uniform(-TRIANGLE_TAG_YAW_JITTER, TRIANGLE_TAG_YAW_JITTER)
            else:
                yaw = rng.uniform(-math.pi, math.pi)
            placed.append(PlacedObject(original.id, float(x), float(y), float(yaw)))
            if spec.is_pickable:
                lanes.append(((float(x), float(y)), normal))
        if len(placed) == len(base.objects):
            break
    else:
        raise ScenarioError(f"seed {seed}: could not place the objects on the table")

    tables = _draw_delivery_tables(base, rng, room)
    colours = [t.colour for t in base.delivery_tables]
    rng.shuffle(colours)
    robot = Pose2D(
        base.robot.x + rng.uniform(-START_JITTER_XY, START_JITTER_XY),
        base.robot.y + rng.uniform(-START_JITTER_XY, START_JITTER_XY),
        base.robot.yaw + rng.uniform(-START_JITTER_YAW, START_JITTER_YAW),
    )
    scenario = replace(
        base,
        name=f"{base.name}-seed{seed}",
        robot=robot,
        objects=tuple(sorted(placed, key=lambda p: p.id)),
        delivery_tables=tuple(
            DeliveryTable(c, x, y) for c, (x, y) in zip(colours, tables, strict=True)
        ),
        human_seed=seed if base.human_order is None else base.human_seed,
        seed=seed,
    )
    validate(scenario, catalog, room)
    return scenario


def _draw_delivery_tables(
    base: Scenario, rng: np.random.Generator, room: Room
) -> list[tuple[float, float]]:
    radius = room.delivery_table["radius"]
    cone_radius = room.cone["radius"]
    (x_min, x_max), (y_min, y_max) = room.delivery_area["x"], room.delivery_area["y"]
    for _attempt in range(100):
        tables: list[tuple[float, float]] = []
        for _ in range(MAX_DRAWS):
            x, y = rng.uniform(x_min, x_max), rng.uniform(y_min, y_max)
            if room.wall_clearance(x, y) - radius < TABLE_WALL_CLEARANCE:
                continue
            if any(
                math.hypot(x - cx, y - cy) - radius - cone_radius < TABLE_SURFACE_GAP
                for cx, cy in base.cones
            ):
                continue
            if any(
                math.hypot(x - tx, y - ty) - 2 * radius < TABLE_SURFACE_GAP for tx, ty in tables
            ):
                continue
            tables.append((float(x), float(y)))
            if len(tables) == len(base.delivery_tables):
                return tables
    raise ScenarioError("could not place the delivery tables in the delivery area")
