"""Node C's settings (config/manipulation.yaml and the room's sizes), read once, and the
figures a pick or a place reports. No ROS."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tiago_routine.operations.arm_model import ArmModel
from tiago_routine.operations.grasps import GraspSettings
from tiago_routine.operations.inverse_kinematics import IkSettings
from tiago_routine.operations.manipulation_scene import SceneSettings
from tiago_routine.operations.motion_planning import PlannerSettings
from tiago_routine.operations.place_check import PlaceCheckSettings


@dataclass(frozen=True)
class ManipulationConfig:
    joints: tuple[str, ...]
    tool_frame: str
    finger_joints: tuple[str, ...]
    gripper_open: float
    gripper_closed: float
    width_tolerance: float
    limit_margin: float
    home: np.ndarray
    vias: tuple[np.ndarray, ...]  # named poses tried as a plan's one stop before OMPL
    safe_pick: np.ndarray
    safe_place: np.ndarray
    scene: SceneSettings
    place_check: PlaceCheckSettings
    grasp: GraspSettings
    ik: IkSettings
    planner: PlannerSettings
    velocity_scale: dict  # of the joints' velocity limits: revolute, prismatic
    acceleration: dict
    transit: dict  # velocity_scale and acceleration of the planned (not Cartesian) moves
    sample_period: float
    delivery_radius: float
    delivery_height: float
    table_size: float
    table_top: float  # the pick-up table's (furniture that never moves, as the walls)
    column_size: float
    table_yaw: float  # rad, the pick-up table's sides' in the map

    @classmethod
    def from_config(cls, config: dict, room: dict) -> ManipulationConfig:
        timing = config["timing"]
        return cls(
            joints=tuple(config["group"]["joints"]),
            tool_frame=config["group"]["tool_frame"],
            finger_joints=tuple(config["gripper"]["joints"]),
            gripper_open=float(config["gripper"]["open"]),
            gripper_closed=float(config["gripper"]["closed"]),
            width_tolerance=float(config["gripper"]["width_tolerance"]),
            limit_margin=float(config["group"]["limit_margin"]),
            home=np.array(config["named_poses"]["home"], float),
            vias=tuple(np.array(config["named_poses"][n], float) for n in config["via_poses"]),
            safe_pick=np.array(config["safe_pick"], float),
            safe_place=np.array(config["safe_place"], float),
            scene=SceneSettings.from_config(config["scene"]),
            place_check=PlaceCheckSettings.from_config(config["place_check"]),
            grasp=GraspSettings.from_config(config["grasp"]),
            ik=IkSettings.from_config(config["ik"]),
            planner=PlannerSettings.from_config(config["planning"]),
            velocity_scale=dict(timing["velocity_scale"]),
            acceleration=dict(timing["acceleration"]),
            transit=dict(timing["transit"]),
            sample_period=float(timing["sample_period"]),
            delivery_radius=float(room["delivery_table"]["radius"]),
            delivery_height=float(room["delivery_table"]["height"]),
            table_size=float(room["pick_table"]["top_size"][0]),
            table_top=float(room["pick_table"]["top_surface_z"]),
            column_size=float(room["pick_table"]["column_size"][0]),
            table_yaw=math.radians(float(room["pick_table"]["yaw"])),
        )

    def timing_limits(self, arm: ArmModel, transit: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """The group's velocity and acceleration limits its motions are timed within (those
        of the transits, with ``transit``)."""

        def per_kind(values: dict) -> np.ndarray:
            return np.where(arm.prismatic, values["prismatic"], values["revolute"])

        limits = self.transit if transit else {
            "velocity_scale": self.velocity_scale, "acceleration": self.acceleration
        }  # fmt: skip
        return (
            arm.velocity * per_kind(limits["velocity_scale"]),
            per_kind(limits["acceleration"]),
        )


@dataclass
class Figures:
    """What the last pick or place cost, for the log and the benchmark."""

    planning_times: list[float] = field(default_factory=list)
    arm_time: float = 0.0
    grasp: str = ""
    depth_cells: int = 0  # the pick's boxes from depth that no detection explains
