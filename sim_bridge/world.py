"""The MuJoCo world: the room, its furniture, the tagged objects and TIAGo, built from a scenario.

``build_spec(scenario)`` makes the ``MjSpec`` tree; ``build_world(scenario)`` compiles it once
into a :class:`World` (model plus the names code needs). Every tagged body has a free joint
and an inactive weld to ``gripper_link`` (the attach/detach pool); the keyframe ``start`` holds
the scenario's initial state, to which ``reset`` returns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
import yaml

from sim_bridge import tiago
from sim_bridge.constants import (
    CONTACT_FLOOR,
    CONTACT_FLOOR_AFFINITY,
    CONTACT_OBJECT,
    CONTACT_OBJECT_AFFINITY,
    CONTACT_STATIC,
    CONTACT_STATIC_AFFINITY,
    TAG_GROUP,
    WORLD_GROUP,
)
from sim_bridge.scenario import Room, Scenario, load_room
from sim_bridge.tags import png_bytes, tag_plate_image
from tiago_routine.models.object_catalog import ObjectCatalog, ObjectSpec, load_catalog
from tiago_routine.util.names import BASE_FRAME
from tiago_routine.util.paths import config_file

GEOM = mujoco.mjtGeom
SLEEP = mujoco.mjtSleepPolicy
TIMESTEP = 0.002  # s
ATTACH_LINK = "gripper_link"
ROBOT_CONTACT_SENSOR = "robot_contacts"
# Off-screen buffer large enough for the top view (the camera needs only 640x480).
OFFSCREEN_SIZE = (1920, 1080)
# Contact of the objects with the table and each other.
OBJECT_FRICTION = (1.0, 0.01, 0.001)
OBJECT_CONDIM = 4
COLOURS = {
    "red": (0.8, 0.1, 0.1, 1.0),
    "green": (0.1, 0.65, 0.15, 1.0),
    "blue": (0.1, 0.2, 0.85, 1.0),
    "gold": (0.85, 0.68, 0.2, 1.0),
    "wood": (0.62, 0.45, 0.28, 1.0),
    "wall": (0.9, 0.9, 0.86, 1.0),
}


@dataclass
class World:
    """A compiled world and the names of what it holds."""

    model: mujoco.MjModel
    spec: mujoco.MjSpec
    scenario: Scenario
    catalog: ObjectCatalog
    room: Room
    object_bodies: dict[int, str]  # tag id -> body name
    welds: dict[str, str]  # object body name -> weld equality name

    def reset(self, data: mujoco.MjData) -> None:
        """Put ``data`` back into the scenario's start state (keyframe ``start``)."""
        mujoco.mj_resetDataKeyframe(self.model, data, self.model.key("start").id)
        mujoco.mj_forward(self.model, data)

    def attach(self, data: mujoco.MjData, body: str) -> None:
        """Weld ``body`` to the gripper where it is now (nothing jumps)."""
        weld = self.model.equality(self.welds[body])
        gripper, held = data.body(ATTACH_LINK), data.body(body)
        # relpose = pose of the held body in the gripper's frame.
        relative_pos = gripper.xmat.reshape(3, 3).T @ (held.xpos - gripper.xpos)
        relative_quat = np.zeros(4)
        gripper_inverse = np.zeros(4)
        mujoco.mju_negQuat(gripper_inverse, gripper.xquat)
        mujoco.mju_mulQuat(relative_quat, gripper_inverse, held.xquat)
        self.model.eq_data[weld.id, 0:3] = 0.0  # anchor at the held body's origin
        self.model.eq_data[weld.id, 3:6] = relative_pos
        self.model.eq_data[weld.id, 6:10] = relative_quat
        self.model.eq_data[weld.id, 10] = 1.0  # torquescale
        data.eq_active[weld.id] = 1
        # A welded object held still would fall asleep, and stay in the air when let go.
        self._sleep_policy(body, SLEEP.mjSLEEP_NEVER)

    def detach(self, data: mujoco.MjData, body: str) -> None:
        data.eq_active[self.model.equality(self.welds[body]).id] = 0
        self._sleep_policy(body, SLEEP.mjSLEEP_AUTO_ALLOWED)  # what the compiler gives it

    def _sleep_policy(self, body: str, policy: mujoco.mjtSleepPolicy) -> None:
        self.model.tree_sleep_policy[self.model.body_treeid[self.model.body(body).id]] = policy

    def tag_in_view(
        self,
        data: mujoco.MjData,
        intrinsics: np.ndarray,
        tag_id: int,
        whole_plate: bool = True,
        margin_px: float = 3.0,
        image_size: tuple[int, int] = (640, 480),
    ) -> bool:
        """Ground truth: whether a tag (its plate, or just its black square) lies wholly in the
        head camera's image, ``margin_px`` inside the edges, and faces the camera enough."""
        camera = data.body("xtion_rgb_optical_frame")
        rotation = camera.xmat.reshape(3, 3)
        tag = data.body(f"{self.object_bodies[tag_id]}_tag")
        axes = tag.xmat.reshape(3, 3)
        half = self.catalog[tag_id].tag_size / 2
        if whole_plate:
            half /= self.catalog.tag_black_fraction
        centre = rotation.T @ (tag.xpos - camera.xpos)
        facing = float(rotation.T @ axes[:, 2] @ -centre)
        if centre[2] <= 0.1 or facing < 0.3 * np.linalg.norm(centre):
            return False
        width, height = image_size
        for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            corner = tag.xpos + half * (sx * axes[:, 0] + sy * axes[:, 1])
            u, v, w = intrinsics @ (rotation.T @ (corner - camera.xpos))
            if not (
                margin_px < u / w < width - margin_px and margin_px < v / w < height - margin_px
            ):
                return False
        return True

    def make_data(self) -> mujoco.MjData:
        data = mujoco.MjData(self.model)
        self.reset(data)
        return data


def _prism_vertices(spec: ObjectSpec) -> list[float]:
    """Vertices of a prism, centred on its bounding box (MuJoCo takes their convex hull)."""
    dims = spec.dimensions
    if spec.shape == "hexagonal_prism":
        r, h = dims["circumradius"], dims["height"]
        ring = [(r * math.cos(a), r * math.sin(a)) for a in np.radians(np.arange(0, 360, 60))]
        return [v for x, y in ring for z in (-h / 2, h / 2) for v in (x, y, z)]
    # Triangular prism: extruded along x, its two 45-degree flanks facing -y and +y.
    b, h, length = dims["base"], dims["height"], dims["length"]
    section = [(-b / 2, -h / 2), (b / 2, -h / 2), (0.0, h / 2)]
    return [v for x in (-length / 2, length / 2) for y, z in section for v in (x, y, z)]


def _add_tag_material(spec: mujoco.MjSpec, tag_id: int, black_fraction: float) -> str:
    """A cube texture whose +z face (MuJoCo's 'front') is the tag; returns the material name."""
    image = tag_plate_image(tag_id, black_fraction)
    spec.assets[f"tag{tag_id}.png"] = png_bytes(image)
    if "white.png" not in spec.assets:
        spec.assets["white.png"] = png_bytes(np.full_like(image, 255))
    texture = spec.add_texture(name=f"tag{tag_id}", type=mujoco.mjtTexture.mjTEXTURE_CUBE)
    faces = ["white.png"] * 6
    faces[4] = f"tag{tag_id}.png"  # right, left, up, down, front (+z), back
    texture.cubefiles = faces
    material = spec.add_material(name=f"tag{tag_id}")
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"tag{tag_id}"
    return material.name


def _static_geom(body: mujoco.MjsBody, **kwargs) -> mujoco.MjsGeom:
    geom = body.add_geom(**kwargs)
    geom.contype, geom.conaffinity = CONTACT_STATIC, CONTACT_STATIC_AFFINITY
    geom.group = WORLD_GROUP
    return geom


def _add_room(spec: mujoco.MjSpec, room: Room) -> None:
    world = spec.worldbody
    floor = world.add_geom(
        name="floor",
        type=GEOM.mjGEOM_PLANE,
        size=[30, 30, 0.1],
        material="floor",
        pos=[6.5, -1.5, 0],
    )
    floor.contype, floor.conaffinity = CONTACT_FLOOR, CONTACT_FLOOR_AFFINITY
    floor.group = WORLD_GROUP
    for name, (x1, y1, x2, y2) in room.walls.items():
        length = math.hypot(x2 - x1, y2 - y1) + room.wall_thickness
        _static_geom(
            world,
            name=f"wall_{name}",
            type=GEOM.mjGEOM_BOX,
            size=[length / 2, room.wall_thickness / 2, room.wall_height / 2],
            pos=[(x1 + x2) / 2, (y1 + y2) / 2, room.wall_height / 2],
            quat=tiago.quat_from_rpy(0, 0, math.atan2(y2 - y1, x2 - x1)),
            rgba=list(COLOURS["wall"]),
        )


def _add_furniture(spec: mujoco.MjSpec, scenario: Scenario, room: Room) -> None:
    world = spec.worldbody
    table = room.pick_table
    tx, ty = scenario.pick_table
    top = table["top_surface_z"]
    sx, sy, sz = table["top_size"]
    fx, fy, fz = table["foot_size"]
    cx, cy = table["column_size"]
    body = world.add_body(name="pick_table", pos=[tx, ty, 0])
    wood = list(COLOURS["wood"])
    _static_geom(
        body,
        name="pick_table_top",
        type=GEOM.mjGEOM_BOX,
        size=[sx / 2, sy / 2, sz / 2],
        pos=[0, 0, top - sz / 2],
        rgba=wood,
    )
    column_height = top - sz - fz
    _static_geom(
        body,
        name="pick_table_column",
        type=GEOM.mjGEOM_BOX,
        size=[cx / 2, cy / 2, column_height / 2],
        pos=[0, 0, fz + column_height / 2],
        rgba=wood,
    )
    _static_geom(
        body,
        name="pick_table_foot",
        type=GEOM.mjGEOM_BOX,
        size=[fx / 2, fy / 2, fz / 2],
        pos=[0, 0, fz / 2],
        rgba=wood,
    )
    radius, height = room.delivery_table["radius"], room.delivery_table["height"]
    for delivery in scenario.delivery_tables:
        body = world.add_body(
            name=f"delivery_table_{delivery.colour}", pos=[delivery.x, delivery.y, 0]
        )
        _static_geom(
            body,
            name=f"delivery_table_{delivery.colour}_geom",
            type=GEOM.mjGEOM_CYLINDER,
            size=[radius, height / 2, 0],
            pos=[0, 0, height / 2],
            rgba=list(COLOURS[delivery.colour]),
        )
    radius, height = room.cone["radius"], room.cone["height"]
    for index, (x, y) in enumerate(scenario.cones):
        body = world.add_body(name=f"cone_{index}", pos=[x, y, 0])
        _static_geom(
            body,
            name=f"cone_{index}_geom",
            type=GEOM.mjGEOM_CYLINDER,
            size=[radius, height / 2, 0],
            pos=[0, 0, height / 2],
            rgba=wood,
        )


def _add_objects(
    spec: mujoco.MjSpec, scenario: Scenario, catalog: ObjectCatalog, room: Room
) -> tuple[dict[int, str], dict[str, str]]:
    bodies, welds = {}, {}
    table_top = room.pick_table["top_surface_z"]
    for placed in scenario.objects:
        obj = catalog[placed.id]
        body = spec.worldbody.add_body(
            name=obj.name,
            pos=[placed.x, placed.y, table_top + obj.height / 2],
            quat=tiago.quat_from_rpy(0, 0, placed.yaw),
        )
        body.add_freejoint(name=f"{obj.name}_joint")
        if obj.shape == "box":
            geom = body.add_geom(type=GEOM.mjGEOM_BOX, size=[s / 2 for s in obj.dimensions["size"]])
        else:
            mesh = spec.add_mesh(name=f"{obj.name}_mesh")
            mesh.uservert = _prism_vertices(obj)
            geom = body.add_geom(type=GEOM.mjGEOM_MESH, meshname=mesh.name)
        geom.name = f"{obj.name}_geom"
        geom.mass = obj.mass
        geom.rgba = list(COLOURS[obj.colour])
        geom.friction = list(OBJECT_FRICTION)
        geom.condim = OBJECT_CONDIM
        geom.contype, geom.conaffinity = CONTACT_OBJECT, CONTACT_OBJECT_AFFINITY
        geom.group = WORLD_GROUP
        # The tag body is the tag frame (on the printed surface); the plate lies under it.
        tag_pos, tag_quat = catalog.tag_pose(obj.id)
        plate_half = obj.tag_size / catalog.tag_black_fraction / 2
        thickness = catalog.tag_plate_thickness
        tag = body.add_body(name=f"{obj.name}_tag", pos=tag_pos, quat=tag_quat)
        tag.add_geom(
            name=f"{obj.name}_tag_geom",
            type=GEOM.mjGEOM_BOX,
            size=[plate_half, plate_half, thickness / 2],
            pos=[0.0, 0.0, -thickness / 2],
            material=_add_tag_material(spec, obj.id, catalog.tag_black_fraction),
            contype=0,
            conaffinity=0,
            group=TAG_GROUP,
            mass=0.0,
        )
        weld = spec.add_equality(
            name=f"attach_{obj.name}",
            type=mujoco.mjtEq.mjEQ_WELD,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=ATTACH_LINK,
            name2=obj.name,
        )
        weld.active = False
        # anchor 0, relpose set at attach time (a zero quaternion means qpos0's), torquescale 1.
        weld.data[:11] = [0.0] * 10 + [1.0]
        bodies[obj.id] = obj.name
        welds[obj.name] = weld.name
    return bodies, welds


def _add_assets_and_options(spec: mujoco.MjSpec) -> None:
    spec.modelname = "tiago_routine_world"
    spec.compiler.degree = False
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    # Objects at rest sleep (MuJoCo's islands): the resting objects' contacts with their tables
    # were most of an idle physics step, and a sleeping object wakes on its own when anything
    # awake touches it, when it is teleported, or when it is welded to the gripper.
    spec.option.enableflags |= mujoco.mjtEnableBit.mjENBL_SLEEP
    spec.visual.global_.offwidth, spec.visual.global_.offheight = OFFSCREEN_SIZE
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.headlight.diffuse = [0.3, 0.3, 0.3]
    spec.visual.quality.shadowsize = 0
    # No multisampling: software rendering pays for every sample (an RGB frame's cost halves
    # without it), and the Xtion's own images are not antialiased either.
    spec.visual.quality.offsamples = 0
    spec.add_texture(
        name="floor",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        width=256,
        height=256,
        rgb1=[0.55, 0.55, 0.52],
        rgb2=[0.5, 0.5, 0.47],
    )
    material = spec.add_material(name="floor", texrepeat=[20, 20], reflectance=0.0)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor"
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        width=64,
        height=64,
        rgb1=[0.75, 0.8, 0.85],
        rgb2=[0.35, 0.4, 0.45],
    )
    for index, pos in enumerate(((4.0, -1.0, 3.0), (10.0, -2.0, 3.0))):
        light = spec.worldbody.add_light(
            name=f"ceiling_{index}", pos=list(pos), dir=[0.3, 0.2, -1.0], castshadow=False
        )
        light.diffuse = [0.35, 0.35, 0.35]
        light.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL


def _add_robot_contact_sensor(spec: mujoco.MjSpec) -> None:
    """MuJoCo counts the contacts of the robot's subtree at every step, so the contact log's
    Python runs only on the steps where the robot touches something (objects resting on the
    tables are in contact at every step)."""
    sensor = spec.add_sensor(
        name=ROBOT_CONTACT_SENSOR,
        type=mujoco.mjtSensor.mjSENS_CONTACT,
        objtype=mujoco.mjtObj.mjOBJ_XBODY,  # the body's subtree
        objname=BASE_FRAME,  # the robot's root body
    )
    sensor.intprm[0] = 1  # data: found (the number of matching contacts)
    sensor.intprm[2] = 1  # one slot


def _start_keyframe(spec: mujoco.MjSpec, model: mujoco.MjModel, scenario: Scenario) -> None:
    """Add keyframe ``start``: the robot at its pose in the start configuration, servos holding."""
    poses = yaml.safe_load(config_file("robot_poses.yaml").read_text())
    start = poses["start"]
    joint_values = dict(zip(poses["joints"], poses["poses"][start["pose"]], strict=True))
    joint_values.update(poses["head"][start["head"]])
    finger = poses["gripper"][start["gripper"]]
    joint_values.update(gripper_right_finger_joint=finger, gripper_left_finger_joint=finger)
    joint_values.update(
        base_x_joint=scenario.robot.x,
        base_y_joint=scenario.robot.y,
        base_yaw_joint=scenario.robot.yaw,
    )
    qpos = model.qpos0.copy()
    for name, value in joint_values.items():
        qpos[model.joint(name).qposadr[0]] = value
    ctrl = np.zeros(model.nu)
    for index in range(model.nu):
        actuator = model.actuator(index)
        joint = model.joint(actuator.trnid[0])
        if actuator.name.endswith("_position"):
            ctrl[index] = qpos[joint.qposadr[0]]
    spec.add_key(name="start", qpos=qpos.tolist(), ctrl=ctrl.tolist(), time=0.0)


def build_spec(
    scenario: Scenario, catalog: ObjectCatalog | None = None, room: Room | None = None
) -> tuple[mujoco.MjSpec, dict, dict]:
    """The world's MjSpec (not compiled), with the object body and weld names."""
    catalog = catalog or load_catalog()
    room = room or load_room()
    spec = mujoco.MjSpec()
    _add_assets_and_options(spec)
    _add_room(spec, room)
    _add_furniture(spec, scenario, room)
    bodies, welds = _add_objects(spec, scenario, catalog, room)
    tiago.add_tiago(spec, spec.worldbody)
    _add_robot_contact_sensor(spec)
    return spec, bodies, welds


def build_world(
    scenario: Scenario, catalog: ObjectCatalog | None = None, room: Room | None = None
) -> World:
    """Build and compile the world for ``scenario``."""
    catalog = catalog or load_catalog()
    room = room or load_room()
    spec, bodies, welds = build_spec(scenario, catalog, room)
    # The keyframe needs the compiled qpos layout, so the spec is compiled twice.
    _start_keyframe(spec, spec.compile(), scenario)
    model = spec.compile()
    return World(
        model=model,
        spec=spec,
        scenario=scenario,
        catalog=catalog,
        room=room,
        object_bodies=bodies,
        welds=welds,
    )
