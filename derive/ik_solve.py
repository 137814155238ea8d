"""Closed-form inverse kinematics of a family, as SymPy expressions of the target pose: every branch, named.

The first family written out: six revolute joints, a spherical wrist at the end (axes 4-6 meet at the wrist
centre ``W``) and the first two axes meeting at the shoulder ``S`` (the PUMA 560 and the arms like it). In the
space-frame product of exponentials, ``T(q) = exp(xi_1 q_1) ... exp(xi_6 q_6) T(0)``, with the axes read exactly at
``q = 0`` (``derive.ik_axes``):

1. the wrist centre of the target, ``W_t = R w + p`` (``w``: the wrist centre in the tool frame at ``q = 0``);
2. the elbow, by ``sp3``: rotations about axes 1 and 2 keep distances from ``S``, so ``q_3`` puts ``W`` at
   ``|W_t - S|`` from ``S`` (two solutions, ``elbow`` +1 or -1);
3. the shoulder, by ``sp2``: ``R(k_1, q_1) R(k_2, q_2) (V - S) = W_t - S`` with ``V`` the wrist centre after
   ``q_3`` (two solutions, ``shoulder``);
4. the wrist, by ``sp2`` then ``sp1``: ``R_4 R_5 R_6 = (R_1 R_2 R_3)^T R R(0)^T``; ``k_6`` is turned by ``R_4 R_5``
   only (two solutions, ``wrist``), then ``q_6`` by a vector at right angles to ``k_6``.

Eight branches; each has its joint angles and its validity (the smallest of its subproblems', ``>= 0`` where the
branch reaches the target), written as a straight-line program (``Solution``). The generated ``ik_all`` and
``ik_validity`` are this program (``derive.functions``; ``closed_form`` says which arms get them); this module is
derivation-time only (SymPy).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.ik_axes import Geometry, Line, classify, frames_at_zero, joint_lines
from derive.ik_subproblems import rotate, sp1, sp2, sp3
from derive.model import ArmModel
from twor_sym.errors import InvalidArgumentError

# Every name of the program starts so: a name the generated code uses for itself, which no parameter of a user's
# description may take (derive.names reserves w, w1, w_... as the printers' own).
PREFIX = "w_"


@dataclass(frozen=True)
class Branch:
    """One solution of the closed form: its name, its joint angles and its validity (symbols of ``steps``)."""

    name: str
    q: tuple[sp.Symbol, ...]
    validity: sp.Symbol


@dataclass(frozen=True)
class Solution:
    """The closed form as a straight-line program: ``steps`` define each symbol from the target and earlier ones.

    Written as a program, not as one expression per joint: the expressions of a later subproblem would repeat
    the earlier ones inside every ``atan2`` (one expression per joint took SymPy 148 s to build and 288 s to
    print for the PUMA 560; the program takes a fraction of a second).
    """

    steps: tuple[tuple[sp.Symbol, sp.Expr], ...]
    branches: tuple[Branch, ...]


def target_symbols() -> tuple[sp.Matrix, sp.Matrix]:
    """The target pose: its rotation ``w_r11 .. w_r33`` (3x3) and position ``w_px, w_py, w_pz`` (3x1, m), base frame."""
    rotation = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"{PREFIX}r{i + 1}{j + 1}", real=True))
    position = sp.Matrix([sp.Symbol(f"{PREFIX}p{c}", real=True) for c in "xyz"])
    return rotation, position


class _Program:
    """The steps of a solution as they are written: ``let`` names an expression and returns its symbol."""

    def __init__(self) -> None:
        self.steps: list[tuple[sp.Symbol, sp.Expr]] = []

    def let(self, name: str, expr: sp.Expr) -> sp.Symbol:
        symbol = sp.Symbol(PREFIX + name, real=True)
        self.steps.append((symbol, expr))
        return symbol

    def vector(self, name: str, v: sp.MatrixBase) -> sp.Matrix:
        return sp.Matrix([self.let(f"{name}_{c}", v[i]) for i, c in enumerate("xyz")])

    def matrix(self, name: str, m: sp.MatrixBase) -> sp.Matrix:
        return sp.Matrix(3, 3, lambda i, j: self.let(f"{name}_{i + 1}{j + 1}", m[i, j]))


def _rotation(k: sp.MatrixBase, t: sp.Expr) -> sp.Matrix:
    return sp.Matrix.hstack(*(rotate(k, t, sp.Matrix(sp.eye(3)[:, j])) for j in range(3)))


def _is_spherical_wrist_family(geometry: Geometry, lines: tuple[Line, ...]) -> bool:
    """Six revolute joints, a spherical wrist at the end, axes 1 and 2 meeting (``spherical_wrist_solution``'s)."""
    return (
        geometry.family == "spherical wrist"
        and geometry.joints == (4, 5, 6)
        and geometry.relations[0] == "intersecting"
        and all(line.joint == "revolute" for line in lines)
    )


def spherical_wrist_solution(arm: ArmModel) -> Solution:
    """The eight branches of a 6R arm with a spherical wrist at the end and intersecting axes 1 and 2."""
    geometry = classify(arm)
    lines = joint_lines(arm)
    if not _is_spherical_wrist_family(geometry, lines):
        raise InvalidArgumentError(
            f"invalid model: {arm.name} is not a 6R arm with a spherical wrist at the end and its first two axes "
            f"meeting ({geometry.describe()}); its closed form is not this family's"
        )
    k = [sp.Matrix(line.direction) for line in lines]
    points = [sp.Matrix(line.point) for line in lines]
    s = sp.Matrix(geometry.meeting[0])
    wrist = sp.Matrix(geometry.meeting[3])
    zero = sp.Matrix(sp.simplify(frames_at_zero(arm)[-1] * arm.tool))
    r0, p0 = zero[:3, :3], zero[:3, 3]
    in_tool = sp.Matrix(sp.simplify(r0.T * (wrist - p0)))
    rotation, position = target_symbols()
    program = _Program()
    target_wrist = program.vector("wt", rotation * in_tool + position)
    distance = program.let("dist", sp.sqrt((target_wrist - s).dot(target_wrist - s)))
    # a constant vector at right angles to k6, for q6
    cross = k[5].cross(k[4])
    helper = cross if any(c != 0 for c in cross) else k[5].cross(sp.Matrix([1, 0, 0]))
    names = {1: "a", -1: "b"}
    branches = []
    for elbow in (1, -1):
        e = names[elbow]
        angle, valid3 = sp3(k[2], wrist - points[2], s - points[2], distance, elbow)
        q3, v3 = program.let(f"q3{e}", angle), program.let(f"v3{e}", valid3)
        moved = program.vector(f"v{e}", points[2] + rotate(k[2], q3, wrist - points[2]))
        for shoulder in (1, -1):
            b = f"{names[shoulder]}{e}"
            t1, t2, valid2 = sp2(k[0], k[1], target_wrist - s, moved - s, shoulder)
            q1, q2, v2 = program.let(f"q1{b}", -t1), program.let(f"q2{b}", t2), program.let(f"v2{b}", valid2)
            arm_rotation = program.matrix(f"m{b}", _rotation(k[0], q1) * _rotation(k[1], q2) * _rotation(k[2], q3))
            wrist_rotation = program.matrix(f"w{b}", arm_rotation.T * rotation * r0.T)
            for flip in (1, -1):
                c = f"{b}{names[flip]}"
                t4, t5, valid5 = sp2(k[3], k[4], wrist_rotation * k[5], k[5], flip)
                q4, q5, v5 = program.let(f"q4{c}", -t4), program.let(f"q5{c}", t5), program.let(f"v5{c}", valid5)
                rest = program.matrix(f"x{c}", (_rotation(k[3], q4) * _rotation(k[4], q5)).T * wrist_rotation)
                angle6, _ = sp1(k[5], helper, rest * helper)
                q6 = program.let(f"q6{c}", angle6)
                validity = program.let(f"valid{c}", sp.Min(v3, v2, v5))
                branches.append(
                    Branch(
                        f"shoulder {names[shoulder]}, elbow {e}, wrist {names[flip]}",
                        (q1, q2, q3, q4, q5, q6),
                        validity,
                    )
                )
    return Solution(tuple(program.steps), tuple(branches))


def closed_form(arm: ArmModel) -> Solution | None:
    """The generated closed form of ``arm``: its family's program, or ``None`` where none is written yet.

    So far the one family above (``spherical_wrist_solution``); the 2-R's own closed form is ``derive.ik``'s.
    """
    if _is_spherical_wrist_family(classify(arm), joint_lines(arm)):
        return spherical_wrist_solution(arm)
    return None


def summary(arm: ArmModel) -> str:
    """The derivation's line on ``arm``'s inverse kinematics: its family, and whether its closed form is generated."""
    geometry = classify(arm)
    if geometry.family == "none":
        return f"inverse kinematics: {geometry.describe()}"
    generated = arm.closed_form_ik or closed_form(arm) is not None
    closed = "generated" if generated else "not generated yet: ik_numerical serves it"
    return f"inverse kinematics: {geometry.describe()} ({closed})"
