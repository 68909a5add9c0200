"""The extra part's observation over many scenes, no ROS: how many looks Node A's routine
(PickupDeliveryRoutine's observation, the real code) takes until its scans hold the three
delivery tables, how often a spot is blocked, and the metres and turns between the looks.

Each look is the bridge's MuJoCo laser in the scene (its noise) with the robot placed at the
pose, the scans through ObstaclesDetector and the tables detector's radius gate; a spot
within the navigation's clearance of a table or cone counts as unreachable (move_base
refuses it), a table counts as found when a candidate lies within the merge distance of it
(the colours, told by the camera, are not part of this bench).

    python bench/bench_observation.py --scenes 100   (the default scene, then seeds 1, 2, ...)
    python bench/bench_observation.py --poses 11.0,-2.8,90 11.0,-2.8,-90   (other poses)
"""

from __future__ import annotations

import argparse
import json
import math
import statistics

import mujoco
import numpy as np
import yaml
from results_file import write_results

from sim_bridge.scenario import load_scenario
from sim_bridge.sensors import LaserScanner
from sim_bridge.tiago import BASE_JOINTS, LASER_SITE
from sim_bridge.world import build_world
from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.models.occupancy_grid import load_map
from tiago_routine.models.routine_report import RoutineReport
from tiago_routine.operations.computer_vision_utils import TablesSettings, table_candidates
from tiago_routine.operations.obstacles_detector import ObstaclesSettings, circles_in_scan, merge
from tiago_routine.operations.pickup_delivery_routine import PickupDeliveryRoutine
from tiago_routine.operations.routine_services import StepError
from tiago_routine.operations.routine_settings import RoutineConfig
from tiago_routine.operations.scan_matcher import ScanMatcher
from tiago_routine.util.navigation_config import load_navigation_config
from tiago_routine.util.paths import config_file

ENTRY = (9.9, -4.2)  # m: through the south passage round the divider, where the robot comes from
STOP_STEP = 0.05  # m along the way to a blocked spot
STOP_MARGIN = 0.05  # m beyond the navigation's clearance: where a blocked robot stops


class ScanLab:
    """The routine's services for the observation alone, on one scene's MuJoCo world."""

    def __init__(
        self,
        scenario,
        settings: TablesSettings,
        config: RoutineConfig,
        walls: ScanMatcher,
        obstacles: ObstaclesSettings,
    ) -> None:
        self.world = build_world(scenario)
        self.data = self.world.make_data()
        self.scanner = LaserScanner(self.world.model)
        self.scenario = scenario
        self.settings = settings
        self.config = config
        self.obstacles = obstacles
        self.walls = walls
        self.rng = np.random.default_rng(0)
        self.pose = (*ENTRY, 0.0)
        self.looks = self.blocked = 0
        self.metres = self.turns = 0.0

    def navigate(self, x, y, yaw, label, passed=None) -> None:
        px, py, _ = self.pose
        if self._clearance(x, y) < self.config.table.wall_clearance:
            # move_base drives on until blocked: the robot stops where the way gets too tight
            self.blocked += 1
            heading, length = math.atan2(y - py, x - px), math.hypot(x - px, y - py)
            for s in np.arange(0.0, length, STOP_STEP):
                sx, sy = px + s * math.cos(heading), py + s * math.sin(heading)
                if self._clearance(sx, sy) < self.config.table.wall_clearance + STOP_MARGIN:
                    break
                self.pose = (sx, sy, heading)
            self.metres += math.hypot(self.pose[0] - px, self.pose[1] - py)
            raise StepError(f"navigation to {label} ({x:.2f}, {y:.2f}): goal in collision")
        self.metres += math.hypot(x - px, y - py)
        self.turns += abs(math.remainder(yaw - self.pose[2], math.tau))
        self.pose = (x, y, yaw)

    def _clearance(self, x: float, y: float) -> float:
        """From (x, y) to the nearest delivery table's or cone's surface."""
        bodies = [(t.x, t.y, self.config.table_radius) for t in self.scenario.delivery_tables]
        bodies += [(cx, cy, self.config.cone_radius) for cx, cy in self.scenario.cones]
        return min(math.hypot(bx - x, by - y) - r for bx, by, r in bodies)

    def where(self):
        return self.pose

    def scan_circles(self):
        model, data = self.world.model, self.data
        for joint, value in zip(BASE_JOINTS, self.pose, strict=True):
            data.qpos[model.joint(joint).qposadr[0]] = value
        mujoco.mj_forward(model, data)
        site = model.site(LASER_SITE).id
        origin, rotation = data.site_xpos[site][:2], data.site_xmat[site].reshape(3, 3)[:2, :2]
        angles = self.scanner.spec.angles
        local = np.column_stack([np.cos(angles), np.sin(angles)])
        per_scan = []
        for _ in range(self.obstacles.scans):
            ranges = self.scanner.scan(data, self.scenario.laser_noise_stddev, self.rng)
            valid = np.isfinite(ranges) & (ranges < self.obstacles.max_range)
            points = origin + (local[valid] * ranges[valid, None]) @ rotation.T
            per_scan.append(circles_in_scan(points, self.walls.distance, self.obstacles))
        self.looks += 1
        return merge(per_scan)

    def detect_tables(self, circles):
        candidates = table_candidates(circles, self.settings, len(self.scenario.delivery_tables))
        found = {}
        for table in self.scenario.delivery_tables:
            near = [
                c
                for c in candidates
                if math.hypot(c.x - table.x, c.y - table.y) < self.settings.merge_distance
            ]
            if not near:
                raise StepError(
                    f"{len(candidates)} candidate(s); the {table.colour} table not among them"
                )
            found[table.colour] = near[0]
        return found

    def wall_clearance(self, x: float, y: float) -> float:
        return float(self.walls.distance(np.array([x]), np.array([y]))[0])

    def status(self, text: str) -> None:
        pass

    def sim_time(self) -> float:
        return 0.0


def run_scene(scenario, settings: TablesSettings, config: RoutineConfig, shared: dict) -> dict:
    """``shared``: what every scene uses alike (the walls, the detector's settings, the
    catalogue), built once."""
    lab = ScanLab(scenario, settings, config, shared["walls"], shared["obstacles"])
    routine = PickupDeliveryRoutine(lab, config, shared["catalog"], extra_points=True)
    routine.report = RoutineReport(order=[], extra_points=True)
    try:
        routine._observe()
        found = True
    except StepError:
        found = False
    return {
        "seed": scenario.seed, "found": found, "looks": lab.looks, "blocked": lab.blocked,
        "metres": round(lab.metres, 2), "turns_rad": round(lab.turns, 2),
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=100, help="the default scene and seeds 1..")
    parser.add_argument("--poses", nargs="*", help="x,y,yaw_deg each: instead of the config's")
    parser.add_argument("--json")
    args = parser.parse_args()
    raw = yaml.safe_load(config_file("routine.yaml").read_text())
    if args.poses:
        raw["observation"]["poses"] = [[float(v) for v in p.split(",")] for p in args.poses]
    room = yaml.safe_load(config_file("room.yaml").read_text())
    config = RoutineConfig.from_config(raw, room)
    settings = TablesSettings.from_config(
        {**raw["tables_detector"], "radius": room["delivery_table"]["radius"]}
    )
    shared = {
        "walls": ScanMatcher(load_map()),
        "obstacles": ObstaclesSettings.from_config(load_navigation_config()),
        "catalog": load_catalog(),
    }
    runs = []
    for k in range(args.scenes):
        runs.append(run_scene(load_scenario(seed=k or None), settings, config, shared))
        print(json.dumps(runs[-1]), flush=True)
    found = [r for r in runs if r["found"]]

    def mean(key: str, among: list[dict]) -> float | None:
        return round(statistics.mean(r[key] for r in among), 2) if among else None

    summary = {
        "scenes": len(runs),
        "poses": raw["observation"]["poses"],
        "found": len(found),
        "found_first_look": sum(r["looks"] == 1 for r in found),
        "found_within_two_looks": sum(r["looks"] <= 2 for r in found),
        "looks_mean": mean("looks", found),
        "looks_max": max((r["looks"] for r in found), default=None),
        "blocked_spots_mean": mean("blocked", runs),
        "metres_mean": mean("metres", found),
        "turns_rad_mean": mean("turns_rad", found),
    }
    for key, value in summary.items():
        print(f"{key:24s} {value}")
    if args.json:
        write_results(args.json, {"summary": summary, "runs": runs})


if __name__ == "__main__":
    main()
