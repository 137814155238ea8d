"""Export any ``SerialArm`` as URDF (for Pinocchio, ROS, ...) and as MuJoCo MJCF, built with ElementTree.

Both files hold the same kinematic tree: a fixed ``base_link``; ``link1 .. linkn``, each moved by ``joint<i>``
about (revolute) or along (prismatic) its frame's z axis; and a massless end-effector frame ``tool0`` at the
origin of D-H frame n (the frame that ``fk`` and ``pose`` give). A link's frame is its joint's frame: for a
modified D-H table that is D-H frame i itself; for a standard table it is frame i-1 carried by the joint
(``Rz(theta_i) Tz(d_i)``), and D-H frame i is ``Tx(a_i) Rx(alpha_i)`` beyond it. Centres of mass and inertia
tensors (about the centre of mass) are transformed into the link frames; the URDF keeps the exact values.

Gravity: URDF has no gravity element, so a consumer must set it itself (Pinocchio: ``model.gravity.linear =
g``); the vector is written in a comment in the file. MJCF sets it in ``<option gravity>``.

MuJoCo refuses a moving body whose mass or inertia is not above ``mjMINVAL`` and checks the triangle inequality
of the principal moments. So the MJCF floors each mass at ``MJCF_MIN_INERTIA`` kg and adds that much to each
principal moment (the mass matrix moves by about 1e-10). A link that only ever turns about its joint axis (link
1, and every link of a planar arm) feels only the moment about that axis, so where its tensor breaks the triangle
inequality (a point mass, the PUMA 560's link 1) the MJCF gives it the moments ``(Izz/2, Izz/2, Izz)`` about
the same axis, which change no joint torque. Any other link that breaks it cannot be written for MuJoCo, and
``export_mjcf`` says which (``InvalidModelError``).

Joint limits: the URDF writes each joint's ``<limit>`` (an unlimited revolute joint gets (-pi, pi), since a URDF
revolute joint needs one; its dynamics do not depend on it), with the joint's effort and velocity limits (or
``UNLIMITED_EFFORT`` and ``UNLIMITED_VELOCITY`` where it has none). The MJCF writes ``limited="true" range="lo hi"`` on
each joint with finite limits (MuJoCo then stops the joint there, with its soft constraint), and leaves unlimited
joints free; ``export_mjcf(arm, limits=False)`` writes none, for comparing the dynamics alone at any state.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING, Any

import numpy as np

from twor_sym.errors import InvalidModelError

if TYPE_CHECKING:
    from twor_sym.arm import SerialArm

MJCF_MIN_INERTIA = 1e-10
# What the URDF writes for a joint without an effort or velocity limit (URDF requires both attributes).
UNLIMITED_EFFORT = "10000"
UNLIMITED_VELOCITY = "100"


def _f(x: float) -> str:
    return repr(float(x)) if float(x) != 0 else "0"


def _vec(v: Any) -> str:
    return " ".join(_f(x) for x in v)


def _rz(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    out = np.eye(4)
    out[:2, :2] = [[c, -s], [s, c]]
    return out


def _rx(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    out = np.eye(4)
    out[1:3, 1:3] = [[c, -s], [s, c]]
    return out


def _translate(x: float, y: float, z: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


def _rpy(rot: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw of ``rot = Rz(yaw) Ry(pitch) Rx(roll)``."""
    pitch = float(np.arctan2(-rot[2, 0], np.hypot(rot[0, 0], rot[1, 0])))
    if abs(np.cos(pitch)) < 1e-12:  # gimbal lock: put the whole rotation about z into yaw
        return 0.0, pitch, float(np.arctan2(-rot[0, 1], rot[1, 1]))
    return float(np.arctan2(rot[2, 1], rot[2, 2])), pitch, float(np.arctan2(rot[1, 0], rot[0, 0]))


def _quat(rot: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation matrix (MuJoCo's order), with w >= 0.

    Shepperd's method: the component of largest magnitude comes from the square root of its diagonal combination,
    the other three from sums and differences of the off-diagonal terms divided by it, so no component is the
    square root of a cancellation (which loses half the digits near half turns).
    """
    m = rot
    k = int(np.argmax([m[0, 0] + m[1, 1] + m[2, 2], m[0, 0], m[1, 1], m[2, 2]]))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] + m[1, 1] + m[2, 2])
        q = np.array([s / 4, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s])
    elif k == 1:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = np.array([(m[2, 1] - m[1, 2]) / s, s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s])
    elif k == 2:
        s = 2.0 * np.sqrt(1.0 - m[0, 0] + m[1, 1] - m[2, 2])
        q = np.array([(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s])
    else:
        s = 2.0 * np.sqrt(1.0 - m[0, 0] - m[1, 1] + m[2, 2])
        q = np.array([(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4])
    if q[0] < 0:
        q = -q
    return tuple(float(v) for v in q / np.linalg.norm(q))  # type: ignore[return-value]


def _transform(flat: np.ndarray) -> np.ndarray:
    """A 4x4 transform from its rotation's rows and its translation (12 numbers)."""
    out = np.eye(4)
    out[:3, :3] = np.asarray(flat[:9], dtype=float).reshape(3, 3)
    out[:3, 3] = flat[9:12]
    return out


def chain(arm: SerialArm) -> dict[str, Any]:
    """The numbers both formats are built from: joint placements, link inertias in the link frames, tool0.

    Returns ``placements`` (n, 4, 4): each joint frame in its parent link frame; ``masses`` (n,); ``coms``
    (n, 3) and ``inertias`` (n, 3, 3) in the link frames; ``tool`` (4, 4): the end-effector frame in link n's frame
    (D-H frame n there, times the arm's tool transform); ``gravity`` (3,). An arm's base transform places its first
    joint in the world (base) link.
    """
    t = arm.model.numpy.model_table(arm.params)
    n = arm.n
    placements, coms, inertias = [], [], []
    trailing = np.eye(4)  # standard D-H: Tx(a_{i-1}) Rx(alpha_{i-1}) of the previous row
    for i in range(n):
        offset = _rz(t["theta"][i]) @ _translate(0.0, 0.0, t["d"][i])
        xx, yy, zz, xy, xz, yz = t["inertia"][i]
        tensor = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        if arm.model.convention == "general":
            placements.append(_transform(t["placement"][i]) @ offset)
            to_link = np.eye(4)
        elif arm.model.convention == "standard":
            placements.append(trailing @ offset)
            to_link = _translate(t["a"][i], 0.0, 0.0) @ _rx(t["alpha"][i])
            trailing = to_link
        else:
            placements.append(_rx(t["alpha"][i]) @ _translate(t["a"][i], 0.0, 0.0) @ offset)
            to_link = np.eye(4)
        rot = to_link[:3, :3]
        coms.append(rot @ t["com"][i] + to_link[:3, 3])
        inertias.append(rot @ tensor @ rot.T)
    if "base" in t:  # frame 0 in the world frame: the first joint is placed in the world (base) link
        placements[0] = _transform(t["base"]) @ placements[0]
    last = trailing if arm.model.convention == "standard" else np.eye(4)
    return {
        "placements": np.array(placements),
        "masses": t["mass"],
        "coms": np.array(coms),
        "inertias": np.array(inertias),
        "tool": last @ _transform(t["tool"]) if "tool" in t else last,
        "gravity": t["gravity"],
    }


def _origin(parent: ET.Element, transform: np.ndarray) -> None:
    ET.SubElement(parent, "origin", xyz=_vec(transform[:3, 3]), rpy=_vec(_rpy(transform[:3, :3])))


def _limits(arm: SerialArm, i: int) -> tuple[float, float]:
    lo, hi = arm.joint_limits[i]
    wide = np.pi if arm.joint_types[i] == "revolute" else 1e3
    return (lo if np.isfinite(lo) else -wide, hi if np.isfinite(hi) else wide)


def _parameters_comment(arm: SerialArm) -> str:
    return f" Parameters: {', '.join(f'{k}={_f(v)}' for k, v in arm.named_params().items()) or 'none (all fixed)'} "


def _comment(text: str) -> ET.Element[Any]:
    """An XML comment holding ``text`` (a user's title): ElementTree does not escape comments, so this does.

    A comment may not contain ``--`` nor end in ``-``, and XML 1.0 admits no control characters but tab and
    newlines; each such sequence is broken up or replaced, so no title can end the comment or make the file invalid.
    """
    clean = "".join(ch if ch in "\t\n\r" or (ch >= " " and ch not in "\x7f\ufffe\uffff") else " " for ch in text)
    while "--" in clean:
        clean = clean.replace("--", "- -")
    if clean.endswith("-"):
        clean += " "
    return ET.Comment(clean)


def _xml(root: ET.Element) -> str:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def export_urdf(arm: SerialArm) -> str:
    """The arm as a URDF document (a string). Set gravity (written in a comment) in the consumer."""
    c = chain(arm)
    robot = ET.Element("robot", name=arm.name)
    robot.append(_comment(f" {arm.model.title}, exported by twor-sym. "))
    robot.append(
        ET.Comment(f" Gravity is not part of URDF: set it to ({_vec(c['gravity'])}) m/s^2 in the base frame. ")
    )
    robot.append(ET.Comment(_parameters_comment(arm)))
    ET.SubElement(robot, "link", name="base_link")
    parent = "base_link"
    for i in range(arm.n):
        kind = arm.joint_types[i]
        joint = ET.SubElement(robot, "joint", name=f"joint{i + 1}", type=kind)
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=f"link{i + 1}")
        _origin(joint, c["placements"][i])
        ET.SubElement(joint, "axis", xyz="0 0 1")
        lo, hi = _limits(arm, i)
        effort, velocity = arm.effort_limits[i], arm.velocity_limits[i]
        ET.SubElement(
            joint,
            "limit",
            lower=_f(lo),
            upper=_f(hi),
            effort=_f(effort) if np.isfinite(effort) else UNLIMITED_EFFORT,
            velocity=_f(velocity) if np.isfinite(velocity) else UNLIMITED_VELOCITY,
        )
        link = ET.SubElement(robot, "link", name=f"link{i + 1}")
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=_vec(c["coms"][i]), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=_f(c["masses"][i]))
        m = c["inertias"][i]
        ET.SubElement(
            inertial,
            "inertia",
            ixx=_f(m[0, 0]),
            ixy=_f(m[0, 1]),
            ixz=_f(m[0, 2]),
            iyy=_f(m[1, 1]),
            iyz=_f(m[1, 2]),
            izz=_f(m[2, 2]),
        )
        parent = f"link{i + 1}"
    tool = ET.SubElement(robot, "joint", name="tool0_joint", type="fixed")
    ET.SubElement(tool, "parent", link=parent)
    ET.SubElement(tool, "child", link="tool0")
    _origin(tool, c["tool"])
    ET.SubElement(robot, "link", name="tool0")
    return '<?xml version="1.0"?>\n' + _xml(robot)


def _mjcf_inertia(arm: SerialArm, i: int, tensor: np.ndarray) -> np.ndarray:
    """The tensor MuJoCo accepts for link ``i`` (see the module docstring)."""
    eig = np.linalg.eigvalsh(tensor)
    tol = 1e-12 * max(1.0, float(eig.max()))
    if eig[2] <= eig[0] + eig[1] + tol:
        return tensor + MJCF_MIN_INERTIA * np.eye(3)
    if i == 0 or arm.model.planar:
        izz = tensor[2, 2]
        return np.diag([izz / 2, izz / 2, izz]) + MJCF_MIN_INERTIA * np.eye(3)
    raise InvalidModelError(
        f"{arm.name}: link {i + 1}'s inertia (principal moments {', '.join(f'{v:.6g}' for v in eig)} kg m^2) breaks "
        "the triangle inequality (the largest must not exceed the sum of the others), which MuJoCo refuses; "
        "Pinocchio (URDF) takes it as it is"
    )


def export_mjcf(arm: SerialArm, timestep: float = 0.001, integrator: str = "RK4", limits: bool = True) -> str:
    """The arm as a MuJoCo MJCF document (a string), with its gravity and contacts disabled.

    ``limits``: each joint with finite limits gets its range (rad or m), which MuJoCo enforces.
    """
    c = chain(arm)
    root = ET.Element("mujoco", model=arm.name)
    root.append(_comment(f" {arm.model.title}, exported by twor-sym. "))
    root.append(ET.Comment(_parameters_comment(arm)))
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false")
    option = ET.SubElement(root, "option", gravity=_vec(c["gravity"]), timestep=_f(timestep), integrator=integrator)
    ET.SubElement(option, "flag", contact="disable")
    parent = ET.SubElement(root, "worldbody")
    ET.SubElement(parent, "geom", name="base", type="cylinder", size="0.05 0.025", rgba="0.3 0.3 0.3 1")
    for i in range(arm.n):
        place = c["placements"][i]
        body = ET.SubElement(
            parent, "body", name=f"link{i + 1}", pos=_vec(place[:3, 3]), quat=_vec(_quat(place[:3, :3]))
        )
        joint = ET.SubElement(
            body,
            "joint",
            name=f"joint{i + 1}",
            type="hinge" if arm.joint_types[i] == "revolute" else "slide",
            axis="0 0 1",
            pos="0 0 0",
        )
        lo, hi = arm.joint_limits[i]
        if limits and np.isfinite(lo) and np.isfinite(hi):
            joint.set("limited", "true")
            joint.set("range", _vec([lo, hi]))
        m = _mjcf_inertia(arm, i, c["inertias"][i])
        ET.SubElement(
            body,
            "inertial",
            pos=_vec(c["coms"][i]),
            mass=_f(max(c["masses"][i], MJCF_MIN_INERTIA)),
            fullinertia=_vec([m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2]]),
        )
        tip = c["placements"][i + 1][:3, 3] if i + 1 < arm.n else c["tool"][:3, 3]
        if np.linalg.norm(tip) > 1e-9:
            ET.SubElement(body, "geom", type="capsule", fromto=f"0 0 0 {_vec(tip)}", size="0.02", rgba="0.2 0.4 0.8 1")
        parent = body
    tool = c["tool"]
    ET.SubElement(parent, "site", name="tool0", pos=_vec(tool[:3, 3]), quat=_vec(_quat(tool[:3, :3])), size="0.02")
    return _xml(root)
