"""TIAGo's URDF, written from the same kinematic table as the MJCF (``sim_bridge.tiago``).

What goes on ``/robot_description`` for robot_state_publisher: each joint's origin, axis and
limits, each link's collision and visual primitives and its inertia as MuJoCo compiles it. There
is no hand-kept second copy: a change to the table changes both descriptions, and a test checks
that the two agree frame by frame.

URDF has no capsule, so a capsule becomes a cylinder between two spheres (the same solid).
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ElementTree

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from sim_bridge.tiago import robot_description_xml
from sim_bridge.tiago_description import GEOM, JOINTS, LINK_SHAPES, Shape

ROOT_LINK = "base_footprint"


def _origin(parent: ElementTree.Element, xyz, rpy=(0.0, 0.0, 0.0)) -> None:
    ElementTree.SubElement(
        parent,
        "origin",
        xyz=" ".join(f"{v:.9g}" for v in xyz),
        rpy=" ".join(f"{v:.9g}" for v in rpy),
    )


def _rpy(rotation: Rotation) -> tuple[float, float, float]:
    """URDF's fixed-axis roll, pitch, yaw. At pitch ±90° scipy warns of gimbal lock and folds
    yaw into roll: the angles still give the same rotation, which is all URDF needs."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return tuple(rotation.as_euler("xyz"))


def _rpy_of_z_towards(direction: np.ndarray) -> tuple[float, float, float]:
    """URDF fixed-axis rpy of a frame whose z points along ``direction``."""
    z = np.array([0.0, 0.0, 1.0])
    direction = direction / np.linalg.norm(direction)
    axis = np.cross(z, direction)
    if np.linalg.norm(axis) < 1e-12:
        return (0.0, 0.0, 0.0) if direction[2] > 0 else (np.pi, 0.0, 0.0)
    angle = np.arccos(np.clip(direction @ z, -1.0, 1.0))
    return _rpy(Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle))


def _primitives(shape: Shape) -> list[tuple[str, dict, tuple, tuple]]:
    """(URDF geometry tag, its attributes, xyz, rpy) of one shape: one primitive, or three for
    a capsule."""
    if shape.type == GEOM.mjGEOM_CAPSULE:
        start, end = np.array(shape.fromto[:3]), np.array(shape.fromto[3:])
        radius = shape.size[0]
        axis = end - start
        rpy = _rpy_of_z_towards(axis)
        cylinder = ("cylinder", {"radius": radius, "length": float(np.linalg.norm(axis))})
        sphere = ("sphere", {"radius": radius})
        zero = (0.0, 0.0, 0.0)
        return [
            (*cylinder, tuple((start + end) / 2.0), rpy),
            (*sphere, tuple(start), zero),
            (*sphere, tuple(end), zero),
        ]
    if shape.type == GEOM.mjGEOM_BOX:
        geometry = ("box", {"size": " ".join(f"{2.0 * s:.6g}" for s in shape.size)})
    elif shape.type == GEOM.mjGEOM_CYLINDER:
        geometry = ("cylinder", {"radius": shape.size[0], "length": 2.0 * shape.size[1]})
    elif shape.type == GEOM.mjGEOM_SPHERE:
        geometry = ("sphere", {"radius": shape.size[0]})
    else:
        raise ValueError(f"no URDF primitive for MuJoCo geom type {shape.type}")
    return [(*geometry, shape.pos, shape.rpy)]


def _add_shapes(link: ElementTree.Element, shapes: tuple[Shape, ...]) -> None:
    for shape in shapes:
        for tag, attributes, xyz, rpy in _primitives(shape):
            for element in ("visual", "collision") if shape.collides else ("visual",):
                node = ElementTree.SubElement(link, element)
                _origin(node, xyz, rpy)
                geometry = ElementTree.SubElement(node, "geometry")
                ElementTree.SubElement(
                    geometry,
                    tag,
                    {
                        key: f"{value:.6g}" if isinstance(value, float) else value
                        for key, value in attributes.items()
                    },
                )
                if element == "visual":
                    material = ElementTree.SubElement(
                        node, "material", name="rgba_" + "_".join(f"{c:g}" for c in shape.rgba)
                    )
                    ElementTree.SubElement(
                        material, "color", rgba=" ".join(f"{c:g}" for c in shape.rgba)
                    )


def _add_inertial(link: ElementTree.Element, model: mujoco.MjModel, name: str) -> None:
    """The link's mass and inertia as MuJoCo compiled them (principal axes at body_iquat)."""
    body = model.body(name)
    if body.mass[0] <= 0.0:
        return
    inertial = ElementTree.SubElement(link, "inertial")
    w, x, y, z = body.iquat
    _origin(inertial, body.ipos, _rpy(Rotation.from_quat([x, y, z, w])))
    ElementTree.SubElement(inertial, "mass", value=f"{body.mass[0]:.6g}")
    ixx, iyy, izz = body.inertia
    ElementTree.SubElement(
        inertial,
        "inertia",
        ixx=f"{ixx:.6g}",
        ixy="0",
        ixz="0",
        iyy=f"{iyy:.6g}",
        iyz="0",
        izz=f"{izz:.6g}",
    )


def urdf_xml() -> str:
    """The robot's URDF as a string (what ``rosrun tiago_routine tiago_urdf`` prints)."""
    model = mujoco.MjModel.from_xml_string(robot_description_xml())
    robot = ElementTree.Element("robot", name="tiago")
    for name in (ROOT_LINK, *(joint.child for joint in JOINTS)):
        link = ElementTree.SubElement(robot, "link", name=name)
        _add_shapes(link, LINK_SHAPES.get(name, ()))
        _add_inertial(link, model, name)
    for joint in JOINTS:
        element = ElementTree.SubElement(robot, "joint", name=joint.name, type=joint.kind)
        _origin(element, joint.xyz, joint.rpy)
        ElementTree.SubElement(element, "parent", link=joint.parent)
        ElementTree.SubElement(element, "child", link=joint.child)
        if joint.kind == "fixed":
            continue
        ElementTree.SubElement(element, "axis", xyz=" ".join(f"{v:g}" for v in joint.axis))
        lower, upper = joint.limits
        ElementTree.SubElement(
            element,
            "limit",
            lower=f"{lower:.6g}",
            upper=f"{upper:.6g}",
            effort=f"{joint.effort:g}",
            velocity=f"{joint.velocity:g}",
        )
    ElementTree.indent(robot)
    return '<?xml version="1.0"?>\n' + ElementTree.tostring(robot, encoding="unicode") + "\n"
