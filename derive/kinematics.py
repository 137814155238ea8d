"""Forward kinematics from a D-H table (standard or modified): link transforms, poses, Jacobians, centres of mass.

All results are SymPy ``ImmutableMatrix`` objects in the base frame, lengths in metres, angles in radians.
Functions cache on the (hashable) model, so a whole derivation computes each quantity once.
"""

from __future__ import annotations

from functools import cache

import sympy as sp
from sympy.simplify.fu import TR8

from derive.model import ArmModel, DHRow, Placement
from twor_sym.errors import InvalidArgumentError


def simplify_trig(expr: sp.Expr) -> sp.Expr:
    """Canonical form of a polynomial in sines and cosines of the joint angles, fast and deterministic.

    Products of sines and cosines are rewritten as sums of sines and cosines of sums of angles (Fu's rule TR8),
    then expanded: the result is a linear combination of ``cos``/``sin`` of integer combinations of the joint
    angles, in which ``sin^2 + cos^2 = 1`` and the angle-addition identities have been applied. Two expressions
    that are equal as trigonometric polynomials get the same form.
    """
    expr = sp.expand(expr)
    if expr.has(sp.sin, sp.cos):
        expr = sp.expand(TR8(expr))
    return expr


def simplify_matrix(m: sp.MatrixBase) -> sp.ImmutableMatrix:
    """``simplify_trig`` applied to every entry."""
    return sp.ImmutableMatrix(m.shape[0], m.shape[1], [simplify_trig(e) for e in m])


def dh_transform(row: DHRow | Placement, convention: str = "standard") -> sp.ImmutableMatrix:
    """D-H link transform, shape (4, 4).

    Standard: ``A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)``; modified: ``A_i = Rx(alpha) Tx(a) Rz(theta) Tz(d)``;
    a general placement: ``A_i = F_i Rz(theta) Tz(d)``.
    """
    ct, st = sp.cos(row.theta), sp.sin(row.theta)
    if isinstance(row, Placement):
        fixed = sp.Matrix(sp.BlockMatrix([[row.rotation, row.translation], [sp.zeros(1, 3), sp.ones(1, 1)]]))
        joint = sp.Matrix([[ct, -st, 0, 0], [st, ct, 0, 0], [0, 0, 1, row.d], [0, 0, 0, 1]])
        return sp.ImmutableMatrix(fixed * joint)
    ca, sa = sp.cos(row.alpha), sp.sin(row.alpha)
    if convention == "modified":
        return sp.ImmutableMatrix(
            [
                [ct, -st, 0, row.a],
                [st * ca, ct * ca, -sa, -sa * row.d],
                [st * sa, ct * sa, ca, ca * row.d],
                [0, 0, 0, 1],
            ]
        )
    return sp.ImmutableMatrix(
        [
            [ct, -st * ca, st * sa, row.a * ct],
            [st, ct * ca, -ct * sa, row.a * st],
            [0, sa, ca, row.d],
            [0, 0, 0, 1],
        ]
    )


@cache
def link_transforms(arm: ArmModel) -> tuple[sp.ImmutableMatrix, ...]:
    """``(A_1, ..., A_n)``: the transform of frame i in frame i-1, each shape (4, 4)."""
    return tuple(dh_transform(row, arm.convention) for row in arm.dh)


@cache
def base_T_links(arm: ArmModel) -> tuple[sp.ImmutableMatrix, ...]:
    """``(T_0^1, ..., T_0^n)``: the pose of each link frame in the base frame, each shape (4, 4), simplified."""
    out: list[sp.ImmutableMatrix] = []
    current = sp.eye(4)
    for a in link_transforms(arm):
        current = simplify_matrix(current * a)
        out.append(current)
    return tuple(out)


def end_effector_position(arm: ArmModel) -> sp.ImmutableMatrix:
    """Origin of frame n in the base frame, shape (3, 1), m."""
    return sp.ImmutableMatrix(base_T_links(arm)[-1][:3, 3])


def end_effector_angle(arm: ArmModel) -> sp.Expr:
    """Planar arms only: the orientation angle of frame n about base z, ``phi = sum of joint angles``, rad."""
    if not arm.planar or any(row.joint != "revolute" for row in arm.dh):
        raise InvalidArgumentError(f"invalid model: {arm.name} is not a planar all-revolute arm; phi is undefined")
    return sp.Add(*[row.theta for row in arm.dh])


def _joint_axes_and_origins(arm: ArmModel) -> list[tuple[sp.ImmutableMatrix, sp.ImmutableMatrix]]:
    """The axis and a point of each joint i in the base frame: ``(z_{i-1}, o_{i-1})`` (standard), ``(z_i, o_i)``."""
    frames = [sp.ImmutableMatrix(sp.eye(4)), *base_T_links(arm)]
    chosen = frames[:-1] if arm.convention == "standard" else frames[1:]
    return [(sp.ImmutableMatrix(f[:3, 2]), sp.ImmutableMatrix(f[:3, 3])) for f in chosen]


def point_jacobian(arm: ArmModel, point: sp.MatrixBase, link: int) -> sp.ImmutableMatrix:
    """Geometric Jacobian of a point rigidly attached to ``link`` (1-based), base frame, shape (6, n).

    Rows 0-2 map joint rates to the point's linear velocity (m/s), rows 3-5 to the link's angular velocity
    (rad/s). Columns of joints beyond ``link`` are zero.
    """
    cols = []
    for j, (row, (z, o)) in enumerate(zip(arm.dh, _joint_axes_and_origins(arm)), start=1):
        if j > link:
            cols.append(sp.zeros(6, 1))
        elif row.joint == "revolute":
            lin = z.cross(sp.Matrix(point) - o)
            cols.append(sp.Matrix([*lin, *z]))
        else:
            cols.append(sp.Matrix([*z, 0, 0, 0]))
    return simplify_matrix(sp.Matrix.hstack(*cols))


@cache
def geometric_jacobian(arm: ArmModel) -> sp.ImmutableMatrix:
    """End-effector geometric Jacobian ``[v; omega] = J(q) dq`` in the base frame, shape (6, n)."""
    return point_jacobian(arm, end_effector_position(arm), arm.n)


@cache
def com_positions(arm: ArmModel) -> tuple[sp.ImmutableMatrix, ...]:
    """Each link's centre of mass in the base frame, each shape (3, 1), m."""
    out = []
    for t, link in zip(base_T_links(arm), arm.links):
        p = t * sp.Matrix([*link.com, 1])
        out.append(simplify_matrix(p[:3, 0]))
    return tuple(out)


@cache
def com_jacobians(arm: ArmModel) -> tuple[sp.ImmutableMatrix, ...]:
    """Geometric Jacobian of each link's centre of mass, each shape (6, n): ``[v_ci; omega_i] = J_ci dq``."""
    return tuple(point_jacobian(arm, p, i) for i, p in enumerate(com_positions(arm), start=1))


def com_velocities(arm: ArmModel) -> tuple[sp.ImmutableMatrix, ...]:
    """Linear velocity of each link's centre of mass in the base frame, each shape (3, 1), m/s."""
    dq = sp.Matrix(arm.dq)
    return tuple(simplify_matrix(j[:3, :] * dq) for j in com_jacobians(arm))
