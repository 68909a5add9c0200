"""The planning scene from what the robot's sensors see (the original's planning-scene
building, on top of operations.manipulation_scene's pieces): the pick-up table's slab found in
the laser scan and turned by the map's heading, the detections, the laser's obstacles, and what
the depth camera leaves possibly occupied on the table (operations.table_occupancy). Reads the
sensors through the ``ArmInterface``; no ROS.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from tiago_routine.errors import TiagoRoutineError
from tiago_routine.models.object_catalog import ObjectCatalog
from tiago_routine.models.planning_scene import PlanningScene
from tiago_routine.operations.arm_interface import ArmInterface
from tiago_routine.operations.arm_model import ArmModel
from tiago_routine.operations.manipulation_scene import (
    PICK_TABLE,
    Detection,
    find_table_column,
    laser_obstacles,
    object_name,
    pick_scene,
    table_slab,
)
from tiago_routine.operations.manipulation_settings import ManipulationConfig
from tiago_routine.operations.table_occupancy import TableOccupancy, table_occupancy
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
        # m: the tallest object the table may hold, padded (what an unseen column may hide)
        self.tallest = max(spec.height for spec in catalog.specs) + config.scene.padding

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

    def for_pick(
        self, detections: list[Detection], target: np.ndarray
    ) -> tuple[PlanningScene, int]:
        """The pick's scene (the head's frames round ``target``, base_footprint), and how many
        depth cells no detection explains."""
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
        occupancy = self._depth_boxes(scene, detections, target)
        if occupancy is None:
            return scene, 0
        for obj in occupancy.boxes:
            scene.add(obj)
        return scene, occupancy.seen_cells

    def _depth_boxes(
        self, scene: PlanningScene, detections: list[Detection], target: np.ndarray
    ) -> TableOccupancy | None:
        """What the depth camera leaves possibly occupied on the table beside the detections
        (a tag Node B missed, space out of its view; table_occupancy), from a frame with the
        head at ``target`` (base_footprint), then at each of the settings' ``depth_views``
        (the near edge on the arm's side, where it swings over the table), or the head's as
        it is when it cannot be moved; None, with a warning, without any."""
        c = self.config
        settings = c.scene
        frames, errors = [], []
        top = scene.objects[PICK_TABLE].position[2] + scene.objects[PICK_TABLE].size[-1]
        views = [target[:2], *settings.depth_views]
        for x, y in views:
            try:
                self.arm.look_at(np.array([x, y, top]))
                frames.append(self.arm.depth_frame(settings.depth_stride))
            except TiagoRoutineError as error:
                errors.append(f"at ({x:.2f}, {y:.2f}): {error}")
        if errors and not frames:  # the head may be stuck: what it sees as it is
            try:
                frames.append(self.arm.depth_frame(settings.depth_stride))
            except TiagoRoutineError as error:
                errors.append(f"as it is: {error}")
        if not frames:
            why = "; ".join(errors)
            self.feedback(f"no depth frame ({why}): the scene has the detections and the laser")
            return None
        if errors:
            self.feedback(f"depth frames missing ({'; '.join(errors)})")
        detected = [scene.objects[object_name(self.catalog[d.id])] for d in detections]
        robot, q = self.robot, self.current()
        robot.set_fixed(
            dict(zip(c.finger_joints, self.arm.joint_positions(c.finger_joints), strict=True))
        )
        occupancy = table_occupancy(
            frames,
            scene.objects[PICK_TABLE],
            detected,
            settings,
            self.tallest,
            own=lambda cloud: robot.own_points(q, cloud, settings.depth_self_padding),
        )
        if occupancy.seen_cells or occupancy.unseen_cells:
            self.feedback(
                f"{occupancy.seen_cells} depth cells on the table that no detection explains"
                f" ({occupancy.unseen_cells} unseen)"
            )
        return occupancy
