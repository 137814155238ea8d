"""Export a ``TwoR`` arm as URDF (for Pinocchio, ROS, ...) and as MuJoCo MJCF.

Both files hold the same kinematic tree: a fixed ``base_link``; ``link1`` turning about z at the base origin
(joint ``joint1``); ``link2`` turning about z at ``(l1, 0, 0)`` of ``link1`` (``joint2``); and a massless
end-effector frame ``tool0`` at ``(l2, 0, 0)`` of ``link2``. Link frames are at the joints (not the D-H frames
at the distal ends); each link's centre of mass is at ``(lc_i, 0, 0)`` in its frame, and its inertia about the
centre of mass is the thin rod ``diag(Ixx, Iyy, Izz) = (0, I_i, I_i)``. Only ``Izz`` enters the planar dynamics.

Gravity: URDF has no gravity element, so a consumer must set it to ``(0, -g, 0)`` itself (Pinocchio:
``model.gravity.linear = [0, -g, 0]``); the value is written in a comment in the file. MJCF sets it in
``<option gravity="0 -g 0">``.

Zero inertia: MuJoCo refuses a moving body whose inertia is not above ``mjMINVAL`` and checks the triangle
inequality, so the MJCF floors each principal inertia at ``MJCF_MIN_INERTIA`` = 1e-10 kg m^2. For the paper's
point masses this adds 1e-10 kg m^2 to each link's ``Izz``: the mass matrix changes by at most 2e-10 kg m^2 in
entries of about 17 to 85 kg m^2 (about 1e-11 relative), far below every tolerance in the cross-checks. The URDF
keeps the exact values (Pinocchio accepts zero inertia).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from twor_sym.twor import TwoR

MJCF_MIN_INERTIA = 1e-10
FORMATS = ("urdf", "mjcf")


def _f(x: float) -> str:
    return repr(float(x))


def _rod_inertia(izz: float, floor: float) -> tuple[float, float, float]:
    izz = max(izz, floor)
    return (floor, izz, izz)


def export_urdf(arm: TwoR) -> str:
    """The arm as a URDF document (a string). Set gravity to ``(0, -g, 0)`` in the consumer."""
    p = arm.parameters()
    lines = [
        '<?xml version="1.0"?>',
        "<!-- The planar 2-R arm exported by twor-sym. -->",
        f"<!-- Gravity is not part of URDF: set it to (0, -{_f(p['g'])}, 0) m/s^2 (along the base -y axis). -->",
        f"<!-- Parameters: {', '.join(f'{k}={_f(v)}' for k, v in p.items())} -->",
        '<robot name="twor">',
        '  <material name="link"><color rgba="0.2 0.4 0.8 1"/></material>',
        '  <link name="base_link">',
        '    <visual><geometry><cylinder radius="0.05" length="0.05"/></geometry></visual>',
        "  </link>",
    ]
    parent, origin = "base_link", "0 0 0"
    for i in (1, 2):
        length, mass, lc, izz = p[f"l{i}"], p[f"m{i}"], p[f"lc{i}"], p[f"I{i}"]
        ixx, iyy, izz = _rod_inertia(izz, 0.0)
        lines += [
            f'  <joint name="joint{i}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link{i}"/>',
            f'    <origin xyz="{origin}" rpy="0 0 0"/>',
            '    <axis xyz="0 0 1"/>',
            '    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10000" velocity="100"/>',
            "  </joint>",
            f'  <link name="link{i}">',
            "    <inertial>",
            f'      <origin xyz="{_f(lc)} 0 0" rpy="0 0 0"/>',
            f'      <mass value="{_f(mass)}"/>',
            f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>',
            "    </inertial>",
            "    <visual>",
            f'      <origin xyz="{_f(length / 2)} 0 0" rpy="0 1.5707963267948966 0"/>',
            f'      <geometry><cylinder radius="0.03" length="{_f(length)}"/></geometry>',
            '      <material name="link"/>',
            "    </visual>",
            "  </link>",
        ]
        parent, origin = f"link{i}", f"{_f(length)} 0 0"
    lines += [
        '  <joint name="tool0_joint" type="fixed">',
        '    <parent link="link2"/>',
        '    <child link="tool0"/>',
        f'    <origin xyz="{origin}" rpy="0 0 0"/>',
        "  </joint>",
        '  <link name="tool0"/>',
        "</robot>",
        "",
    ]
    return "\n".join(lines)


def export_mjcf(arm: TwoR, timestep: float = 0.001, integrator: str = "RK4") -> str:
    """The arm as a MuJoCo MJCF document (a string), gravity ``(0, -g, 0)`` and contacts disabled."""
    p = arm.parameters()
    bodies = []
    indent = "    "
    pos = "0 0 0"
    for i in (1, 2):
        length, mass, lc = p[f"l{i}"], p[f"m{i}"], p[f"lc{i}"]
        ixx, iyy, izz = _rod_inertia(p[f"I{i}"], MJCF_MIN_INERTIA)
        bodies += [
            f'{indent}<body name="link{i}" pos="{pos}">',
            f'{indent}  <joint name="joint{i}" type="hinge" axis="0 0 1" pos="0 0 0"/>',
            f'{indent}  <inertial pos="{_f(lc)} 0 0" mass="{_f(mass)}" diaginertia="{_f(ixx)} {_f(iyy)} {_f(izz)}"/>',
            f'{indent}  <geom type="capsule" fromto="0 0 0 {_f(length)} 0 0" size="0.03" rgba="0.2 0.4 0.8 1"/>',
        ]
        indent += "  "
        pos = f"{_f(length)} 0 0"
    bodies.append(f'{indent}<site name="tool0" pos="{pos}" size="0.02"/>')
    for _ in (2, 1):
        indent = indent[:-2]
        bodies.append(f"{indent}</body>")
    return "\n".join(
        [
            '<mujoco model="twor">',
            "  <!-- The planar 2-R arm exported by twor-sym; gravity along the base -y axis. -->",
            f"  <!-- Parameters: {', '.join(f'{k}={_f(v)}' for k, v in p.items())} -->",
            '  <compiler angle="radian" inertiafromgeom="false"/>',
            f'  <option gravity="0 {_f(-p["g"])} 0" timestep="{_f(timestep)}" integrator="{integrator}">',
            '    <flag contact="disable"/>',
            "  </option>",
            "  <worldbody>",
            '    <geom name="base" type="cylinder" size="0.05 0.025" rgba="0.3 0.3 0.3 1"/>',
            *bodies,
            "  </worldbody>",
            "</mujoco>",
            "",
        ]
    )
