"""NodeA (the original's): the routine's proxy. Asks the human node for the order, builds the
navigation tree and visits it (operations.pickup_delivery_routine), calling the navigation
server, Node B and Node C; with ``~extra_points_flag`` it finds the delivery tables itself
(DeliveryTablesDetector: laser + camera).

Publishes ``/node_a/status`` (std_msgs/String, latched): what it is doing, which object, k of 3;
the last message starts with "finished" or "failed". ``~report`` (path) gets its own account
of the run as JSON (with the reason when it stops early). The human's order comes first (each
answer time-bounded, a bad one asked again); then every other server is waited for with a
timeout; it exits 1 when the routine could not run or not every object was delivered.
Parameters: ``~extra_points_flag`` (default true), ``~report`` (default: none).
"""

from __future__ import annotations

import json
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import rospy
import tf2_ros
import yaml
from geometry_msgs.msg import Point, PointStamped
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetPlan
from std_msgs.msg import String

from tiago_routine.adapters.delivery_tables_detector import (
    DeliveryTablesDetector,
    TablesSettings,
)
from tiago_routine.adapters.depth_camera import DepthCamera
from tiago_routine.adapters.navigation_action_client import (
    NAVIGATION_ACTION,
    PLAN_SERVICE,
    NavigationActionClient,
)
from tiago_routine.adapters.node_c_action_client import MANIPULATION_ACTION, NodeCActionClient
from tiago_routine.adapters.ros_clients import (
    ServiceLostError,
    call_service,
    wait_for_action_server,
)
from tiago_routine.adapters.scan_obstacles import ScanStream, scan_circles
from tiago_routine.adapters.tf_lookup import TF_ERRORS, lookup
from tiago_routine.adapters.tiago_head_controller import TiagoHeadController
from tiago_routine.errors import InvalidOrderError, TiagoRoutineError
from tiago_routine.models.object_catalog import ObjectCatalog, load_catalog
from tiago_routine.models.occupancy_grid import grid_from_message
from tiago_routine.operations.costmap import Costmap, CostmapSettings
from tiago_routine.operations.global_planner import route_costs
from tiago_routine.operations.human_order import ask_valid_order
from tiago_routine.operations.obstacles_detector import ObstaclesSettings
from tiago_routine.operations.pickup_delivery_routine import PickupDeliveryRoutine
from tiago_routine.operations.routine_services import Detections, StepError
from tiago_routine.operations.routine_settings import RoutineConfig
from tiago_routine.operations.scan_matcher import ScanMatcher
from tiago_routine.operations.table_survey import SurveySettings, unexplained_bodies
from tiago_routine.srv import DetectedObjects, Objs
from tiago_routine.util.conversions import from_transform, pose_of
from tiago_routine.util.names import BASE_FRAME, MAP_FRAME
from tiago_routine.util.navigation_config import load_navigation_config
from tiago_routine.util.paths import config_file
from tiago_routine.util.planar import transform_pose3d

HUMAN_SERVICE = "/human_objects_srv"
DETECTION_SERVICE = "/detected_objects"


class StartError(TiagoRoutineError):
    """A server Node A needs did not come up."""


def wait_for_service(name: str, kind, timeout: float) -> rospy.ServiceProxy:
    rospy.loginfo("node_a: waiting for %s", name)
    try:
        rospy.wait_for_service(name, timeout=timeout)
    except rospy.ROSException as error:
        raise StartError(f"no {name} service after {timeout} s") from error
    return rospy.ServiceProxy(name, kind)


def human_order(config: dict, valid_ids) -> list[int]:
    """The human node's order of all objects, validated, asked again when invalid."""
    timeouts = config["timeouts"]
    human = wait_for_service(HUMAN_SERVICE, Objs, float(timeouts["start"]))

    def ask() -> list[int]:
        try:
            return list(human(ready=True, all_objs=True).ids)
        except rospy.ServiceException as error:
            raise TiagoRoutineError(f"{HUMAN_SERVICE} failed: {error}") from error

    return ask_valid_order(
        ask,
        valid_ids,
        int(config["recovery"]["human_attempts"]),
        float(timeouts["human"]),
        lambda reason: rospy.logwarn("node_a: %s; asking again", reason),
    )


class RosServices:
    """RoutineServices over ROS: the proxy's clients."""

    def __init__(
        self, config: dict, timeouts: dict, status: rospy.Publisher, catalog: ObjectCatalog
    ) -> None:
        self.timeouts = timeouts
        self._status = status
        self.catalog = catalog
        self.known: dict[int, tuple[tuple, tuple]] = {}  # map pose of every tag seen, by id
        self.tf = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf)
        start = float(timeouts["start"])
        wait_for_service(DETECTION_SERVICE, DetectedObjects, start)
        wait_for_service(PLAN_SERVICE, GetPlan, start)
        self.navigation = NavigationActionClient(self.tf, timeouts)
        self.manipulation = NodeCActionClient(catalog, timeouts)
        for name, client in (
            (NAVIGATION_ACTION, self.navigation.client),
            (MANIPULATION_ACTION, self.manipulation.client),
        ):
            rospy.loginfo("node_a: waiting for %s", name)
            if not wait_for_action_server(client, start):
                raise StartError(f"no {name} action server after {start} s")
        try:
            grid = rospy.wait_for_message("/map", OccupancyGrid, timeout=start)
        except rospy.ROSException as error:
            raise StartError(f"no /map within {start} s (map_server down?)") from error
        self.grid = grid_from_message(grid)
        # The walls' distance field takes ~0.5 s wall (3.5 s of sim at the start-up's real-time
        # factor): it is built while the routine starts; the first look-up waits for it.
        self._walls = ThreadPoolExecutor(max_workers=1).submit(ScanMatcher, self.grid)
        navigation = load_navigation_config()
        self.obstacle_settings = ObstaclesSettings.from_config(navigation)
        self.costmap_settings = CostmapSettings.from_config(navigation)
        self.cost_scale = float(navigation["costmap"]["cost_scale"])
        self._route_map: tuple[tuple, Costmap] | None = None  # route_costs' last (obstacles, map)
        self.scans = ScanStream(self.obstacle_settings.scans)
        try:
            head = TiagoHeadController(self.tf, server_timeout=start)
        except TiagoRoutineError as error:
            raise StartError(str(error)) from error
        room = yaml.safe_load(config_file("room.yaml").read_text())
        tables = TablesSettings.from_config(
            {**config["tables_detector"], "radius": room["delivery_table"]["radius"]}
        )
        colours = sorted({s.colour for s in self.catalog.specs if s.is_pickable})
        self.tables = DeliveryTablesDetector(
            head, self.tf, tables, colours, self.navigation.turn_to
        )
        self.head = head
        self.camera = DepthCamera(self.tf)
        self.survey = SurveySettings.from_config(config["survey"])
        table = config["pick_table"]
        self.pick_table = (
            (float(table["centre"][0]), float(table["centre"][1])),
            float(room["pick_table"]["top_size"][0]) / 2,
            float(room["pick_table"]["top_surface_z"]),
        )

    # --- RoutineServices ---------------------------------------------------------------------
    def status(self, text: str) -> None:
        rospy.loginfo("node_a: %s", text)
        self._status.publish(String(data=text))

    def sim_time(self) -> float:
        return rospy.Time.now().to_sec()

    @property
    def walls(self) -> ScanMatcher:
        return self._walls.result()

    def wall_clearance(self, x: float, y: float) -> float:
        return float(self.walls.distance(np.array([x]), np.array([y]))[0])

    def route_costs(self, origin, points, obstacles) -> list[float]:
        """The global planner's costs on the map with ``obstacles`` (x, y, radius) marked, from
        ``origin`` (None: where the robot is) to each point (the way the routine ranks
        delivery poses and the corners it leaves the pick-up table by)."""
        origin = origin or self.where()
        if origin is None:
            return [float("inf")] * len(points)  # no ranking: the poses keep their order
        key = tuple(map(tuple, obstacles))
        if self._route_map is None or self._route_map[0] != key:  # one per delivery, not per call
            costmap = Costmap(self.grid, self.costmap_settings)
            costmap.mark_discs(obstacles)
            costmap.update()
            self._route_map = (key, costmap)
        return route_costs(self._route_map[1], origin[:2], points, self.cost_scale)

    def navigate(self, x: float, y: float, yaw: float, label: str, passed=None) -> None:
        self.navigation.navigate(x, y, yaw, label, passed)

    def plan_to(self, x: float, y: float):
        return self.navigation.plan_to(x, y)

    def where(self):
        return self.navigation.where()

    def scan_circles(self):
        self.navigation.arrive()
        try:
            return scan_circles(
                self.tf,
                self.walls.distance,
                self.obstacle_settings,
                self.scans,
                self.navigation.arrived,
            )
        except RuntimeError as error:
            raise StepError(f"obstacles detector: {error}") from error

    def detect(self, expected_ids: tuple[int, ...] = ()) -> Detections:
        self.navigation.arrive()
        # Only while Node C serves: a respawned one tucks an arm left in the view first.
        start = float(self.timeouts["start"])
        if not self.manipulation.serving(start):
            raise StepError(f"no {MANIPULATION_ACTION} action server within {start:.0f} s")
        try:
            response = call_service(
                DETECTION_SERVICE,
                DetectedObjects,
                {"is_ready": True, "expected_ids": list(expected_ids)},
                float(self.timeouts["detection"]),
                float(self.timeouts["start"]),
            )
        except ServiceLostError as error:
            raise StepError(str(error)) from error
        positions = {}
        robot = None
        if response.objects or response.obstacles:
            frame = response.header.frame_id or BASE_FRAME
            try:
                robot = from_transform(
                    lookup(self.tf, MAP_FRAME, frame, response.header.stamp, 2.0)
                )
            except TF_ERRORS as error:
                raise StepError(f"no transform {MAP_FRAME} -> {frame}: {error}") from error
            entries = [(o.object_id, o.object_position) for o in response.objects]
            entries += [(o.obstacle_id, o.obstacle_position) for o in response.obstacles]
            for tag_id, pose in entries:
                self.known[int(tag_id)] = transform_pose3d(robot, *pose_of(pose))
                positions[int(tag_id)] = self.known[int(tag_id)][0][:2]
        return Detections(response, positions, response.message, robot)

    def pick(self, target: int, detections: Detections, remembered: tuple[int, ...]) -> None:
        self.navigation.arrive()
        self.manipulation.pick(target, detections, {i: self.known[i] for i in remembered})

    def place(self, target: int) -> None:
        self.navigation.arrive()
        self.manipulation.place(target)

    def detect_tables(self, circles):
        self.navigation.arrive()
        try:
            return self.tables.detect(circles)
        except TiagoRoutineError as error:
            raise StepError(str(error)) from error

    def unexplained(self, tags):
        """The head at the pick-up table's centre, one depth frame: its bodies (table_survey)."""
        self.navigation.arrive()
        (x, y), half, top = self.pick_table
        centre = PointStamped()
        centre.header.frame_id, centre.header.stamp = MAP_FRAME, rospy.Time(0)
        centre.point = Point(x, y, top)
        try:
            self.head.look_at(centre)
            points = self.camera.points(MAP_FRAME, self.survey.stride, self.survey.max_range)
        except TiagoRoutineError as error:
            raise StepError(str(error)) from error
        return unexplained_bodies(points, (x, y), half, top, tags, self.survey)


def main() -> None:
    rospy.init_node("node_a")
    extra = bool(rospy.get_param("~extra_points_flag", True))
    report_path = str(rospy.get_param("~report", "") or "")
    status = rospy.Publisher("/node_a/status", String, queue_size=10, latch=True)
    config = yaml.safe_load(config_file("routine.yaml").read_text())
    room = yaml.safe_load(config_file("room.yaml").read_text())
    catalog = load_catalog()
    began = time.monotonic()

    def finish(data: dict, text: str, code: int) -> None:
        """Write the account (the reason included), publish the last status, exit."""
        data.update(wall_s=time.monotonic() - began, sim_s_end=rospy.Time.now().to_sec())
        if report_path:
            Path(report_path).parent.mkdir(parents=True, exist_ok=True)
            Path(report_path).write_text(json.dumps(data, indent=2))
        (rospy.loginfo if code == 0 else rospy.logerr)("node_a: %s", text)
        status.publish(String(data=text))
        rospy.sleep(1.0)  # the latched status reaches late subscribers
        sys.exit(code)

    try:  # the order first: a bad answer stops the routine before anything moves
        order = human_order(config, catalog.pickable_ids)
    except (StartError, InvalidOrderError) as error:
        finish({"order": [], "extra_points": extra, "error": str(error)}, f"failed: {error}", 1)
    try:
        services = RosServices(config, config["timeouts"], status, catalog)
    except StartError as error:
        finish({"order": order, "extra_points": extra, "error": str(error)}, f"failed: {error}", 1)
    services.status(f"ready (extra points {'on' if extra else 'off'})")
    services.status(f"order {order}")
    routine = PickupDeliveryRoutine(
        services, RoutineConfig.from_config(config, room), catalog, extra
    )
    try:
        report = routine.run(order)
    except Exception as error:  # a bug must still end with a status, not a silent death
        rospy.logerr("node_a: routine crashed", exc_info=True)
        data = routine.report.as_dict() if routine.report else {"order": order}
        finish({**data, "error": repr(error)}, f"failed: internal error: {error!r}", 1)
    done = report.delivered == len(order)
    summary = ", ".join(
        f"{o.name}: {'delivered' if o.delivered else 'NOT delivered (' + o.reason + ')'}"
        for o in report.objects
    )
    outcome = "finished" if done else "failed"
    finish(
        report.as_dict(),
        f"{outcome}: {report.delivered}/{len(order)} delivered; {summary}",
        0 if done else 1,
    )
