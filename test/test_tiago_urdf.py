"""The URDF on /robot_description agrees with the MJCF the simulator runs: every joint and
frame, and each frame's pose in named configurations (forward kinematics of the URDF, written
here from its XML, against MuJoCo's), within 1 mm and 1 mrad."""

import xml.etree.ElementTree as ElementTree

import mujoco
import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from sim_bridge.tiago import robot_description_xml
from sim_bridge.tiago_urdf import ROOT_LINK, urdf_xml
from sim_bridge.urdf_cache import cached_urdf_xml, source_key
from tiago_routine.util.paths import config_file

POSITION_TOLERANCE_M = 1e-3
ANGLE_TOLERANCE_RAD = 1e-3


@pytest.fixture(scope="module")
def urdf() -> ElementTree.Element:
    return ElementTree.fromstring(urdf_xml())


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(robot_description_xml())


def _floats(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split()])


def urdf_forward_kinematics(urdf: ElementTree.Element, q: dict[str, float]) -> dict:
    """Each link's 4x4 pose in the root link at joint positions ``q`` (missing joints at 0)."""
    joints = {j.find("child").get("link"): j for j in urdf.findall("joint")}
    poses = {ROOT_LINK: np.eye(4)}

    def pose(link: str) -> np.ndarray:
        if link not in poses:
            joint = joints[link]
            origin = joint.find("origin")
            local = np.eye(4)
            local[:3, :3] = Rotation.from_euler("xyz", _floats(origin.get("rpy"))).as_matrix()
            local[:3, 3] = _floats(origin.get("xyz"))
            motion = np.eye(4)
            value = q.get(joint.get("name"), 0.0)
            axis = _floats(joint.find("axis").get("xyz")) if joint.find("axis") is not None else 0
            if joint.get("type") == "revolute":
                motion[:3, :3] = Rotation.from_rotvec(axis * value).as_matrix()
            elif joint.get("type") == "prismatic":
                motion[:3, 3] = axis * value
            poses[link] = pose(joint.find("parent").get("link")) @ local @ motion
        return poses[link]

    return {link.get("name"): pose(link.get("name")) for link in urdf.findall("link")}


def named_configurations() -> dict[str, dict[str, float]]:
    config = yaml.safe_load(config_file("robot_poses.yaml").read_text())
    configurations = {"zero": {}}
    for name, values in config["poses"].items():
        q = dict(zip(config["joints"], values, strict=True))
        q.update(head_1_joint=0.7, head_2_joint=-0.6, gripper_right_finger_joint=0.03)
        q["gripper_left_finger_joint"] = 0.02
        configurations[name] = q
    return configurations


def test_every_body_and_joint_of_the_mjcf_is_in_the_urdf(urdf, model):
    links = {link.get("name") for link in urdf.findall("link")}
    bodies = {model.body(i).name for i in range(1, model.nbody)}
    assert links == bodies
    urdf_joints = {j.get("name"): j for j in urdf.findall("joint") if j.get("type") != "fixed"}
    mjcf_joints = {model.joint(i).name for i in range(model.njnt)} - {
        "base_x_joint", "base_y_joint", "base_yaw_joint"
    }  # fmt: skip
    assert set(urdf_joints) == mjcf_joints
    for name, joint in urdf_joints.items():
        limit = joint.find("limit")
        low, high = model.joint(name).range
        assert float(limit.get("lower")) == pytest.approx(low, abs=1e-6), name
        assert float(limit.get("upper")) == pytest.approx(high, abs=1e-6), name
        assert float(limit.get("velocity")) == pytest.approx(model.joint(name).user[0]), name


def test_the_tree_has_one_root_and_every_link_one_parent(urdf):
    children = [j.find("child").get("link") for j in urdf.findall("joint")]
    assert len(children) == len(set(children))
    links = {link.get("name") for link in urdf.findall("link")}
    assert links - set(children) == {ROOT_LINK}


@pytest.mark.parametrize("configuration", sorted(named_configurations()))
def test_urdf_forward_kinematics_matches_mujoco(urdf, model, configuration):
    q = named_configurations()[configuration]
    data = mujoco.MjData(model)
    for name, value in q.items():
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
    mujoco.mj_kinematics(model, data)
    root = model.body(ROOT_LINK).id
    root_rotation = data.xmat[root].reshape(3, 3)
    poses = urdf_forward_kinematics(urdf, q)
    for link, pose in poses.items():
        body = model.body(link).id
        position = root_rotation.T @ (data.xpos[body] - data.xpos[root])
        rotation = root_rotation.T @ data.xmat[body].reshape(3, 3)
        error = np.linalg.norm(pose[:3, 3] - position)
        angle = Rotation.from_matrix(pose[:3, :3].T @ rotation).magnitude()
        assert error < POSITION_TOLERANCE_M, f"{link}: {error * 1000:.3f} mm off"
        assert angle < ANGLE_TOLERANCE_RAD, f"{link}: {angle:.5f} rad off"


def test_collision_primitives_cover_every_colliding_geom(urdf, model):
    """As many URDF collision solids as the MJCF has colliding geoms (a capsule counts three)."""
    expected = 0
    for geom in range(model.ngeom):
        if model.geom_contype[geom] == 0 or model.geom_bodyid[geom] == 0:
            continue
        expected += 3 if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_CAPSULE else 1
    assert len(urdf.findall("link/collision")) == expected


def test_the_launch_files_urdf_comes_from_the_cache_once_written(tmp_path, monkeypatch):
    built = urdf_xml()
    assert cached_urdf_xml(tmp_path) == built
    (kept,) = tmp_path.glob("tiago-*.urdf")
    assert source_key() in kept.name
    kept.write_text("<robot name='kept'/>")
    assert cached_urdf_xml(tmp_path) == "<robot name='kept'/>"  # read, not rebuilt
    monkeypatch.setattr("importlib.metadata.version", lambda _name: "0.0.0")
    assert source_key() not in kept.name  # another MuJoCo: another key, a fresh URDF
    assert cached_urdf_xml(tmp_path) == built
