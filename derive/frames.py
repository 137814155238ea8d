"""Rigid transforms: rotations about the coordinate axes, exact where the angle is, and numeric chain poses."""

from __future__ import annotations

import math
from typing import Any

import sympy as sp

from derive.model import ArmModel, Placement


def rx(a: sp.Expr) -> sp.Matrix:
    """The rotation by ``a`` (rad) about the x axis, 3x3; exact where ``a`` is."""
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a: sp.Expr) -> sp.Matrix:
    """The rotation by ``a`` (rad) about the y axis, 3x3; exact where ``a`` is."""
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a: sp.Expr) -> sp.Matrix:
    """The rotation by ``a`` (rad) about the z axis, 3x3; exact where ``a`` is."""
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def transform(rotation: sp.MatrixBase, translation: sp.MatrixBase) -> sp.Matrix:
    """The 4x4 homogeneous transform ``[rotation translation; 0 1]``."""
    out = sp.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


def numeric_pose(model: ArmModel, q: Any) -> Any:
    """The tool pose (4x4 NumPy array) of a general-placement ``model`` with no parameters at ``q``."""
    import numpy as np

    zero = {v: 0 for v in model.q}
    t = np.eye(4)
    for row, value in zip(model.dh, q):
        assert isinstance(row, Placement)
        fixed = np.eye(4)
        fixed[:3, :3] = np.array(row.rotation.tolist(), dtype=float)
        fixed[:3, 3] = np.array(row.translation.tolist(), dtype=float).ravel()
        motion = np.eye(4)
        if row.joint == "revolute":
            angle = value + float(row.theta.subs(zero))  # the joint variable plus its constant offset
            motion[:2, :2] = [[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]]
        else:
            motion[2, 3] = value + float(row.d.subs(zero))
        t = t @ fixed @ motion
    return t @ np.array(model.tool.tolist(), dtype=float)
