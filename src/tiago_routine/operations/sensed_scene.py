"""The planning scene from what the robot's sensors see (the original's planning-scene
building, on top of operations.manipulation_scene's pieces): the pick-up table's slab found in
the laser scan and turned by the map's heading, the detections, the laser's obstacles, and the
depth camera's bodies that no detection explains. Reads the sensors through the
``ArmInterface``; no ROS.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from tiago_routine.errors import TiagoRoutineError
from tiago_routine.models.object_catalog import ObjectCatalog
from tiago_routine.models.planning_scene import CollisionObject, PlanningScene
from tiago_routine.operations.arm_interface import ArmInterface
from tiago_routine.operations.arm_model import ArmModel
from tiago_routine.operations.manipulation_scene import (
    PICK_TABLE,
    Detection,
    depth_occupancy,
    find_table_column,
    laser_obstacles,
    object_name,
    pick_scene,
    table_slab,
)
from tiago_routine.operations.manipulation_settings import ManipulationConfig
from tiago_routine.util.names import MAP_FRAME


class SensedScene:
    """``robot``: the arm alone (what the depth camera sees of itself), at the joints
    ``current()`` reads."""

    def __init__(
        self,
        arm: ArmInterface,
        catalog: ObjectCatalog,
        config: ManipulationConfig,
        robot: ArmModel,
        current: Callable[[], np.ndarray],
        feedback: Callable[[str], None],
    ) -> None:
        self.arm = arm
        self.catalog = catalog
        self.config = config
        self.robot = robot
        self.current = current
        self.feedback = feedback

    def table_yaw(self) -> float | None:
        """The pick-up table's yaw in the base frame (the map's less the robot's heading, from
        localization), None without the map."""
        heading = self.arm.heading_in(MAP_FRAME)
        if heading is None:
            return None
        return math.remainder(self.config.table_yaw - heading, math.tau)

    def table_only(self) -> PlanningScene:
        """The pick-up table's slab where the laser sees its column (empty without it)."""
        c = self.config
        scene = PlanningScene()
        column = find_table_column(self.arm.scan_points(), c.column_size, c.scene)
        if column is not None:
            scene.add(table_slab(column, c.table_top, c.table_size, c.scene, self.table_yaw()))
        return scene

    def for_pick(self, detections: list[Detection]) -> tuple[PlanningScene, int]:
        """The pick's scene, and how many depth cells no detection explains."""
        c = self.config
        scene = PlanningScene()
        points = self.arm.scan_points()
        column = find_table_column(points, c.column_size, c.scene)
        if column is None:
            self.feedback("the table's column is not in the scan: the slab covers the detections")
        table_yaw = self.table_yaw()
        if column is not None and table_yaw is None:
            self.feedback("no heading in the map: the table's slab is the disc round its column")
        for obj in pick_scene(detections, self.catalog, c.scene, column, c.table_size, table_yaw):
            scene.add(obj)
        for obj in laser_obstacles(points, c.scene, [scene.objects[PICK_TABLE]]):
            scene.add(obj)
        boxes = self._unexplained(scene, detections)
        for obj in boxes:
            scene.add(obj)
        return scene, len(boxes)

    def _unexplained(
        self, scene: PlanningScene, detections: list[Detection]
    ) -> list[CollisionObject]:
        """What the depth camera sees on the table that no detection explains (a tag Node B
        missed), as boxes; none, with a warning, when there is no depth frame."""
        c = self.config
        settings = c.scene
        try:
            points = self.arm.depth_points(settings.depth_stride, settings.depth_range)
        except TiagoRoutineError as error:
            self.feedback(f"no depth frame ({error}): the scene has the detections and the laser")
            return []
        detected = [scene.objects[object_name(self.catalog[d.id])] for d in detections]
        robot, q = self.robot, self.current()
        robot.set_fixed(
            dict(zip(c.finger_joints, self.arm.joint_positions(c.finger_joints), strict=True))
        )
        boxes = depth_occupancy(
            points,
            scene.objects[PICK_TABLE],
            detected,
            settings,
            own=lambda cloud: robot.own_points(q, cloud, settings.depth_self_padding),
        )
        if boxes:
            self.feedback(f"{len(boxes)} depth cells on the table that no detection explains")
        return boxes
