"""URDFs for the tests and the benchmark: the serial arms of ``example-robot-data``, and random serial arms.

The random ones have random origins (xyz, rpy), axes, masses and inertias; fixed joints with masses inside the
chain; revolute, continuous and prismatic joints; a fixed branch off the chain. They are written with
ElementTree (an independent writer: not twor-sym's own exporter), and read by twor-sym and by Pinocchio.
"""

from __future__ import annotations

import importlib.metadata
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

# name: (file in example-robot-data, tip, locked joints). The Kinova is the Jaco 2 (j2s6s200): example-robot-data
# ships no Gen3. The Panda's fingers are a branch off its hand (and one mimics the other): locked half open.
ROBOTS: dict[str, tuple[str, str | None, dict[str, float]]] = {
    "ur3": ("ur_description/urdf/ur3_robot.urdf", None, {}),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None, {}),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", None, {}),
    "panda": (
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
    ),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None, {}),
    "jaco2": ("kinova_description/robots/kinova.urdf", None, {}),
}


def robots_directory() -> Path | None:
    """Where ``example-robot-data`` keeps its robots, or ``None`` when it is not installed."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


def pinocchio_model(urdf: Path, locks: dict[str, float]) -> Any:
    """Pinocchio's model of ``urdf`` (its own parser), with the ``locks`` joints held at their values."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    if locks:
        q0 = pin.neutral(model)
        for joint, value in locks.items():
            q0[model.joints[model.getJointId(joint)].idx_q] = value
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in locks], q0)
    return model


def _fmt(values: np.ndarray | list[float]) -> str:
    return " ".join(repr(float(v)) for v in values)


def _inertial(link: ET.Element, rng: np.random.Generator) -> None:
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=_fmt(rng.uniform(-0.1, 0.1, 3)), rpy=_fmt(rng.uniform(-math.pi, math.pi, 3)))
    ET.SubElement(inertial, "mass", value=repr(float(rng.uniform(0.2, 3.0))))
    # a physical body: principal moments that satisfy the triangle inequality
    a, b = rng.uniform(0.01, 0.1, 2)
    c = rng.uniform(abs(a - b) + 1e-3, a + b)
    moments = {"ixx": repr(float(a)), "iyy": repr(float(b)), "izz": repr(float(c))}
    ET.SubElement(inertial, "inertia", **moments, ixy="0", ixz="0", iyz="0")


def _axis(rng: np.random.Generator) -> list[float]:
    if rng.random() < 0.5:  # along a coordinate axis, either sign
        axis = [0.0, 0.0, 0.0]
        axis[int(rng.integers(3))] = float(rng.choice([-1.0, 1.0]))
        return axis
    v = rng.normal(size=3)
    return list(v / np.linalg.norm(v))


def random_urdf(seed: int, joints: int = 4, name: str = "random_arm") -> str:
    """A URDF of a serial arm with ``joints`` moving joints and fixed joints with masses between some of them."""
    rng = np.random.default_rng(seed)
    robot = ET.Element("robot", name=name)
    ET.SubElement(robot, "link", name="base_link")
    parent = "base_link"
    kinds = ["revolute", "continuous", "prismatic"]
    count = 0
    k = 0
    while count < joints:
        k += 1
        fixed = count > 0 and rng.random() < 0.3
        kind = "fixed" if fixed else kinds[int(rng.integers(3))] if count > 0 else "revolute"
        child = f"link{k}"
        link = ET.SubElement(robot, "link", name=child)
        _inertial(link, rng)
        joint = ET.SubElement(robot, "joint", name=f"joint{k}", type=kind)
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        rpy = rng.uniform(-math.pi, math.pi, 3) if rng.random() < 0.7 else rng.integers(-2, 3, 3) * math.pi / 2
        ET.SubElement(joint, "origin", xyz=_fmt(rng.uniform(-0.3, 0.3, 3)), rpy=_fmt(rpy))
        if kind != "fixed":
            ET.SubElement(joint, "axis", xyz=_fmt(_axis(rng)))
            count += 1
            if kind == "revolute":
                ET.SubElement(joint, "limit", lower="-2.5", upper="2.0", velocity="3.0", effort="50.0")
            elif kind == "prismatic":
                ET.SubElement(joint, "limit", lower="-0.2", upper="0.3", velocity="1.0", effort="200.0")
        parent = child
        if count == 2 and not fixed and k < 20:  # a fixed branch off the chain, with a mass: folded into link k
            branch = ET.SubElement(robot, "link", name=f"branch{k}")
            _inertial(branch, rng)
            bj = ET.SubElement(robot, "joint", name=f"branch_joint{k}", type="fixed")
            ET.SubElement(bj, "parent", link=child)
            ET.SubElement(bj, "child", link=f"branch{k}")
            ET.SubElement(bj, "origin", xyz=_fmt(rng.uniform(-0.2, 0.2, 3)), rpy=_fmt(rng.uniform(-3, 3, 3)))
    tool = ET.SubElement(robot, "link", name="tool")
    tj = ET.SubElement(robot, "joint", name="tool_joint", type="fixed")
    ET.SubElement(tj, "parent", link=parent)
    ET.SubElement(tj, "child", link="tool")
    ET.SubElement(tj, "origin", xyz=_fmt(rng.uniform(-0.1, 0.1, 3)), rpy=_fmt(rng.uniform(-3, 3, 3)))
    del tool
    ET.indent(robot)
    return ET.tostring(robot, encoding="unicode")
