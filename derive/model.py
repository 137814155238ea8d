"""Robot descriptions: a D-H table plus each link's inertial parameters, symbolic or numeric.

Conventions used throughout ``derive/``:

* Standard (distal) Denavit-Hartenberg: ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``; frame ``i`` sits at
  the distal end of link ``i``, its x axis along the link (the paper's Table 1). Joint ``i`` moves about (or
  along) ``z_{i-1}``.
* Modified (proximal, Craig/Khalil) Denavit-Hartenberg: ``A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``;
  a row holds ``(a_{i-1}, alpha_{i-1}, d_i, theta_i)`` and frame ``i`` sits on joint ``i``, which moves about
  (or along) ``z_i``.
* Each link's centre of mass is given in its own frame ``i`` (metres) and its inertia tensor about the centre of
  mass, in the axes of frame ``i`` (kg m^2).
* Gravity is a vector in the base frame (m/s^2); the potential energy is ``V = -sum_i m_i g . p_ci``, zero at the
  base origin. For the planar arms shipped here ``g = (0, -g, 0)``, so ``V = sum_i m_i g y_ci`` as in the paper.
* Joint variables are ``q1..qn`` (rad or m), velocities ``dq1..dqn``, accelerations ``ddq1..ddqn``.

* General placements (``convention = "general"``, what a URDF gives): each row is a ``Placement``, a fixed
  transform ``F_i`` (any rotation, any translation) followed by the joint's motion about or along its own z axis,
  ``A_i = F_i Rz(theta_i) Tz(d_i)``. Modified D-H is the special case ``F_i = Rx(alpha_{i-1}) Tx(a_{i-1})``; a URDF
  joint about any axis becomes one by turning its child frame so that the axis is z (``derive.urdf``). The
  end-effector frame is frame ``n`` times the model's constant ``tool`` transform.
* Any arm may have a constant ``base`` transform (frame 0 in the world frame, in which gravity, poses and
  Jacobians are given) and ``tool`` transform (the end effector in frame ``n``); both default to the identity.
  A D-H table read off a URDF needs them (``derive.dh_table``).

Models are frozen and hashable (every matrix is a ``sympy.ImmutableMatrix``) so the derivation functions can
cache on them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import sympy as sp

from twor_sym.errors import InvalidArgumentError

JointKind = Literal["revolute", "prismatic"]


class UserText(str):
    """Text from a user's description (a title, a parameter's documentation): data, never code.

    The code generator's templates may emit it only through the escaping filter of the output's language
    (``derive.codegen.environment``); a template that prints it raw fails the derivation.
    """

    __slots__ = ()


Convention = Literal["standard", "modified", "general"]
Method = Literal["lagrange", "newton_euler"]
# The range each parameter must lie in, checked by the runtime: > 0, >= 0, or any finite number.
Bound = Literal["positive", "nonnegative", "finite"]


@dataclass(frozen=True)
class DHRow:
    """One row of a standard D-H table; the joint variable appears in ``theta`` (revolute) or ``d`` (prismatic)."""

    a: sp.Expr
    alpha: sp.Expr
    d: sp.Expr
    theta: sp.Expr
    joint: JointKind = "revolute"


@dataclass(frozen=True)
class Placement:
    """One joint placed by a fixed transform, moving about (revolute) or along (prismatic) its own z axis.

    ``A_i = [rotation translation; 0 1] Rz(theta) Tz(d)``: the joint variable appears in ``theta`` (revolute) or
    ``d`` (prismatic); the other holds a constant. ``rotation`` is a 3x3 rotation matrix and ``translation`` a 3x1
    vector (m), both in the parent frame ``i-1``; entries may be exact numbers, floats or parameters.
    """

    rotation: sp.ImmutableMatrix
    translation: sp.ImmutableMatrix
    theta: sp.Expr
    d: sp.Expr
    joint: JointKind = "revolute"


@dataclass(frozen=True)
class LinkInertia:
    """Inertial parameters of one link.

    mass : Expr, kg
    com : ImmutableMatrix, shape (3, 1), m, centre of mass in the link's own D-H frame ``i``
    inertia : ImmutableMatrix, shape (3, 3), kg m^2, about the centre of mass, in frame ``i`` axes
    """

    mass: sp.Expr
    com: sp.ImmutableMatrix
    inertia: sp.ImmutableMatrix


@dataclass(frozen=True)
class ArmModel:
    """A serial arm: D-H table, links, gravity, and the ordered list of symbolic parameters.

    ``params`` is the argument order of every generated function's ``params`` input; ``defaults`` gives each
    parameter's value for the shipped default arm (SI units), ``param_bounds`` the range the runtime enforces.
    ``method`` chooses the derivation of the dynamics: ``"lagrange"`` (energies, the Lagrangian and the
    Euler-Lagrange equations, expanded and simplified: the paper's method, for small arms) or
    ``"newton_euler"`` (a customised recursive Newton-Euler, linear in the number of joints).
    ``joint_limits`` holds ``(lower, upper)`` per joint (rad or m; infinite when unlimited); ``velocity_limits``
    (rad/s or m/s) and ``effort_limits`` (N m or N) one positive value per joint (infinite when unlimited), as a
    URDF's ``<limit velocity effort>``.
    """

    name: str
    title: str
    dh: tuple[DHRow | Placement, ...]
    links: tuple[LinkInertia, ...]
    gravity: sp.ImmutableMatrix
    params: tuple[sp.Symbol, ...]
    defaults: tuple[tuple[str, float], ...]
    param_docs: tuple[tuple[str, str], ...]
    closed_form_ik: bool = False
    convention: Convention = "standard"
    method: Method = "lagrange"
    param_bounds: tuple[tuple[str, Bound], ...] = ()
    joint_limits: tuple[tuple[float, float], ...] = ()
    velocity_limits: tuple[float, ...] = ()
    effort_limits: tuple[float, ...] = ()
    tool: sp.ImmutableMatrix = field(default_factory=lambda: sp.ImmutableMatrix(sp.eye(4)))
    base: sp.ImmutableMatrix = field(default_factory=lambda: sp.ImmutableMatrix(sp.eye(4)))
    joint_names: tuple[str, ...] = ()
    q: tuple[sp.Symbol, ...] = field(init=False)
    dq: tuple[sp.Symbol, ...] = field(init=False)
    ddq: tuple[sp.Symbol, ...] = field(init=False)
    tau: tuple[sp.Symbol, ...] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "title", UserText(self.title))
        object.__setattr__(self, "param_docs", tuple((k, UserText(doc)) for k, doc in self.param_docs))
        n = len(self.dh)
        if n == 0:
            raise InvalidArgumentError("invalid model: the D-H table is empty; it needs at least one joint row")
        if len(self.links) != n:
            raise InvalidArgumentError(f"invalid model: {n} D-H rows but {len(self.links)} links; they must match")
        if self.gravity.shape != (3, 1):
            raise InvalidArgumentError(f"invalid model: gravity must be a 3x1 vector, got shape {self.gravity.shape}")
        object.__setattr__(self, "q", joint_symbols("q", n))
        object.__setattr__(self, "dq", joint_symbols("dq", n))
        object.__setattr__(self, "ddq", joint_symbols("ddq", n))
        object.__setattr__(self, "tau", joint_symbols("tau", n))
        for i, (row, link) in enumerate(zip(self.dh, self.links), start=1):
            carrier = row.theta if row.joint == "revolute" else row.d
            if self.q[i - 1] not in carrier.free_symbols:
                raise InvalidArgumentError(
                    f"invalid model: row {i} is {row.joint} but q{i} does not appear in its "
                    f"{'theta' if row.joint == 'revolute' else 'd'} entry ({carrier})"
                )
            if link.com.shape != (3, 1) or link.inertia.shape != (3, 3):
                raise InvalidArgumentError(f"invalid model: link {i} needs a 3x1 centre of mass and a 3x3 inertia")
            if link.inertia != link.inertia.T:
                raise InvalidArgumentError(f"invalid model: link {i} inertia tensor is not symmetric")
        names = [str(p) for p in self.params]
        if len(set(names)) != len(names):
            raise InvalidArgumentError(f"invalid model: parameter names repeat: {names}")
        used = set().union(*(self._expressions_free_symbols()))
        missing = sorted(str(s) for s in used - set(self.params) - set(self.q))
        if missing:
            raise InvalidArgumentError(f"invalid model: symbols {missing} are used but not listed in params")
        if [k for k, _ in self.defaults] != names:
            raise InvalidArgumentError("invalid model: defaults must list every parameter, in params order")
        if [k for k, _ in self.param_docs] != names:
            raise InvalidArgumentError("invalid model: param_docs must list every parameter, in params order")
        if not self.param_bounds:
            object.__setattr__(self, "param_bounds", tuple((k, "finite") for k in names))
        if [k for k, _ in self.param_bounds] != names:
            raise InvalidArgumentError("invalid model: param_bounds must list every parameter, in params order")
        if not self.joint_limits:
            inf = float("inf")
            object.__setattr__(self, "joint_limits", tuple((-inf, inf) for _ in range(n)))
        if len(self.joint_limits) != n or any(not lo < hi for lo, hi in self.joint_limits):
            raise InvalidArgumentError(
                "invalid model: joint_limits needs one (lower, upper) pair per joint with lower < upper"
            )
        for kind in ("velocity_limits", "effort_limits"):
            if not getattr(self, kind):
                object.__setattr__(self, kind, tuple(float("inf") for _ in range(n)))
            values = getattr(self, kind)
            if len(values) != n or any(not (isinstance(v, float) and v > 0) for v in values):
                raise InvalidArgumentError(f"invalid model: {kind} needs one positive float per joint (inf: none)")
        if self.convention not in ("standard", "modified", "general"):
            raise InvalidArgumentError(
                f"invalid model: convention {self.convention!r}; allowed: 'standard', 'modified', 'general'"
            )
        row_type: type = Placement if self.convention == "general" else DHRow
        if not all(isinstance(row, row_type) for row in self.dh):
            raise InvalidArgumentError(
                f"invalid model: convention {self.convention!r} needs every row to be a {row_type.__name__}"
            )
        if self.convention == "general":
            for i, row in enumerate(self.dh, start=1):
                assert isinstance(row, Placement)
                _check_rotation(f"row {i}", row.rotation, row.translation)
        for which in ("base", "tool"):
            t = getattr(self, which)
            if t.shape != (4, 4) or list(t[3, :]) != [0, 0, 0, 1]:
                raise InvalidArgumentError(f"invalid model: {which} must be a 4x4 homogeneous transform")
            _check_rotation(which, t[:3, :3], t[:3, 3])
        if self.method == "lagrange" and (self.convention == "general" or not self.bare):
            raise InvalidArgumentError(
                "invalid model: method 'lagrange' takes D-H tables without base or tool transforms; use 'newton_euler'"
            )
        if not self.joint_names:
            object.__setattr__(self, "joint_names", tuple(f"joint{i}" for i in range(1, n + 1)))
        if len(self.joint_names) != n or len(set(self.joint_names)) != n:
            raise InvalidArgumentError(f"invalid model: joint_names needs {n} distinct names, one per joint")
        if self.method not in ("lagrange", "newton_euler"):
            raise InvalidArgumentError(f"invalid model: method {self.method!r}; allowed: 'lagrange', 'newton_euler'")

    def _expressions_free_symbols(self) -> list[set[sp.Basic]]:
        out: list[set[sp.Basic]] = [set(self.gravity.free_symbols)]
        out.append(set(self.tool.free_symbols) | set(self.base.free_symbols))
        for row, link in zip(self.dh, self.links):
            if isinstance(row, Placement):
                out.append(set(row.rotation.free_symbols) | set(row.translation.free_symbols))
                fixed: tuple[sp.Expr, ...] = (row.d, row.theta, link.mass)
            else:
                fixed = (row.a, row.alpha, row.d, row.theta, link.mass)
            for e in fixed:
                out.append(set(sp.sympify(e).free_symbols))
            out.append(set(link.com.free_symbols) | set(link.inertia.free_symbols))
        return out

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.dh)

    @property
    def bare(self) -> bool:
        """Whether the arm's base and tool transforms are both the identity (frame 0 is the base, frame n the tool)."""
        return self.tool == sp.eye(4) and self.base == sp.eye(4)

    @property
    def planar(self) -> bool:
        """Whether the arm moves in the base xy plane: every joint revolute, every twist and offset ``d`` zero.

        Then every joint axis is the base z axis direction, the end-effector angle ``phi = sum of the joint
        angles`` is defined, and the kinematic outputs keep only their x, y (and no angular) rows. Read off
        the D-H table, never declared.
        """
        if not self.bare:
            return False
        if self.convention == "general":
            return all(
                isinstance(row, Placement)
                and row.joint == "revolute"
                and row.rotation == sp.eye(3)
                and row.translation[2] == 0
                and row.d == 0
                for row in self.dh
            )
        return all(
            isinstance(row, DHRow) and row.joint == "revolute" and row.alpha == 0 and row.d == 0 for row in self.dh
        )

    @property
    def dh_rows(self) -> tuple[DHRow, ...]:
        """The D-H table of a standard or modified arm; an arm of general placements has none."""
        rows = tuple(row for row in self.dh if isinstance(row, DHRow))
        if len(rows) != len(self.dh):
            raise InvalidArgumentError(f"invalid model: {self.name} has general joint placements, not a D-H table")
        return rows

    @property
    def joint_units(self) -> tuple[str, ...]:
        """The unit of each joint variable: "rad" (revolute) or "m" (prismatic)."""
        return tuple("rad" if row.joint == "revolute" else "m" for row in self.dh)


def _check_rotation(where: str, rotation: sp.MatrixBase, translation: sp.MatrixBase) -> None:
    """A numeric rotation must be orthonormal with determinant 1 (to 1e-9); a symbolic one is the caller's."""
    if rotation.shape != (3, 3) or translation.shape != (3, 1):
        raise InvalidArgumentError(f"invalid model: {where}: needs a 3x3 rotation and a 3x1 translation")
    if rotation.free_symbols:
        return
    import numpy as np  # one numeric check on the derivation side

    r = np.array(rotation.tolist(), dtype=float)
    if not np.allclose(r.T @ r, np.eye(3), atol=1e-9) or abs(np.linalg.det(r) - 1.0) > 1e-9:
        raise InvalidArgumentError(f"invalid model: {where}: the rotation is not orthonormal with determinant 1")


def joint_symbols(prefix: str, n: int) -> tuple[sp.Symbol, ...]:
    """Real symbols ``prefix1 .. prefixn``."""
    return tuple(sp.Symbol(f"{prefix}{i}", real=True) for i in range(1, n + 1))


def planar_nr(n: int, name: str, title: str, defaults: dict[str, float]) -> ArmModel:
    """A planar n-R arm: D-H rows (l_i, 0, 0, q_i*), uniform links with the centre of mass at ``lc_i`` from joint i.

    Parameters per link: length ``l_i`` (m), mass ``m_i`` (kg), distance of the centre of mass from joint ``i``
    along the link ``lc_i`` (m), inertia about the centre of mass about z ``I_i`` (kg m^2); and ``g`` (m/s^2),
    gravity along the base -y axis. Frame ``i`` is at the distal end, so the centre of mass is at
    ``(lc_i - l_i, 0, 0)`` in frame ``i``.
    """
    q = joint_symbols("q", n)
    ls = joint_symbols("l", n)
    ms = joint_symbols("m", n)
    lcs = joint_symbols("lc", n)
    inertias = joint_symbols("I", n)
    ls = tuple(sp.Symbol(str(s), positive=True) for s in ls)
    ms = tuple(sp.Symbol(str(s), positive=True) for s in ms)
    lcs = tuple(sp.Symbol(str(s), real=True) for s in lcs)
    inertias = tuple(sp.Symbol(str(s), nonnegative=True) for s in inertias)
    g = sp.Symbol("g", nonnegative=True)
    dh = tuple(DHRow(a=ls[i], alpha=sp.S.Zero, d=sp.S.Zero, theta=q[i]) for i in range(n))
    links = tuple(
        LinkInertia(
            mass=ms[i],
            com=sp.ImmutableMatrix([lcs[i] - ls[i], 0, 0]),
            inertia=sp.ImmutableMatrix(sp.diag(0, 0, inertias[i])),
        )
        for i in range(n)
    )
    params = (*ls, *ms, *lcs, *inertias, g)
    docs: list[tuple[str, str]] = []
    for i in range(n):
        docs.append((f"l{i + 1}", f"length of link {i + 1} (D-H a_{i + 1}), m"))
    for i in range(n):
        docs.append((f"m{i + 1}", f"mass of link {i + 1}, kg"))
    for i in range(n):
        docs.append((f"lc{i + 1}", f"distance of link {i + 1}'s centre of mass from joint {i + 1}, m"))
    for i in range(n):
        docs.append((f"I{i + 1}", f"inertia of link {i + 1} about its centre of mass, about z, kg m^2"))
    docs.append(("g", "gravitational acceleration, along the base -y axis, m/s^2"))
    return ArmModel(
        name=name,
        title=title,
        dh=dh,
        links=links,
        gravity=sp.ImmutableMatrix([0, -g, 0]),
        params=params,
        defaults=tuple((str(p), float(defaults[str(p)])) for p in params),
        param_docs=tuple(docs),
        closed_form_ik=(n == 2),
        param_bounds=tuple(
            (str(p), "positive" if str(p)[0] in "lm" and not str(p).startswith("lc") else "nonnegative")
            if not str(p).startswith("lc")
            else (str(p), "finite")
            for p in params
        ),
    )


# The paper's arm: l1 = l2 = 1 m, m1 = m2 = 16.92 kg point masses at the link ends, g = 9.81 m/s^2 along -y.
PAPER_DEFAULTS = {
    "l1": 1.0,
    "l2": 1.0,
    "m1": 16.92,
    "m2": 16.92,
    "lc1": 1.0,
    "lc2": 1.0,
    "I1": 0.0,
    "I2": 0.0,
    "g": 9.81,
}


def planar_2r() -> ArmModel:
    """The paper's planar 2-R arm (Table 1), with symbolic lengths, masses, centres of mass and inertias."""
    return planar_nr(2, "twor", "planar 2-R arm", PAPER_DEFAULTS)


def planar_3r() -> ArmModel:
    """A planar 3-R arm of the same structure, used to show the derivation is general over the D-H table."""
    defaults = {
        "l1": 1.0,
        "l2": 0.8,
        "l3": 0.5,
        "m1": 10.0,
        "m2": 8.0,
        "m3": 4.0,
        "lc1": 0.5,
        "lc2": 0.4,
        "lc3": 0.25,
        "I1": 0.8,
        "I2": 0.4,
        "I3": 0.1,
        "g": 9.81,
    }
    return planar_nr(3, "threer", "planar 3-R arm", defaults)
