"""A URDF file read into an ``ArmModel`` of general joint placements: the chain from a base link to a tip link.

The file is parsed by ``urdf_parser_py`` as the ROS project releases it on PyPI (``urdfdom-py``, which adam uses
too): it keeps each origin's ``xyz`` and ``rpy`` as written, where yourdfpy and Pinocchio turn them into matrices
at once; it reads the XML with lxml, which loads no external entities and no network resources. What it accepts
is then checked here, and what a serial chain cannot hold is refused with one line naming the element:

* joints: ``revolute``, ``continuous`` and ``prismatic`` about or along any axis (normalised, as Pinocchio does);
  ``fixed`` joints are merged into their parent's body exactly (masses, first moments and inertias combined, the
  parallel-axis theorem); ``floating`` and ``planar`` joints are refused, and so are ``mimic`` joints unless
  locked (``locks``: a joint held at a value is a fixed joint there);
* the chain runs from ``base`` (default: the root link) to ``tip`` (default: the last link that joints move, or
  the end of a single chain of fixed joints after it). A branch off the chain (a gripper's fingers) is folded into
  the body it hangs from when its joints are fixed or locked, and refused, naming its joint, when one moves.
  Links upstream of the base, and branches of the base link itself, are the environment: they do not move.
* every origin's ``xyz`` and ``rpy`` as given (``rpy`` is roll, pitch, yaw about the fixed x, y, z axes:
  ``R = Rz(yaw) Ry(pitch) Rx(roll)``); position, velocity and effort limits into the model's limits.

Each joint's frame is turned so that its axis is z (``Placement``: ``A_i = F_i Rz(q_i)``, or ``Tz(q_i)``); an axis
along a coordinate axis gets an exact turn (zeros and ones that the derivation folds away), another one the
rotation of z onto it. The link inertias are expressed in those frames, and the tip link's frame is the model's
``tool`` transform of frame n.

Numbers are read as written: an angle that is a multiple of pi/2 to double precision (``1.5707963267948966``)
is taken as that multiple exactly; any other (``1.57079632679``, ``1.5708``) stays the float it is, unless the
caller asks to snap angles within ``snap`` rad of a multiple of pi/2 (``twor-sym derive --snap TOL``), and then
``UrdfArm.snapped`` says which were snapped and by how much.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import sympy as sp

from derive.description import MAX_JOINTS, NAME, RESERVED, DescriptionError
from derive.frames import numeric_pose, rx, ry, rz
from derive.model import ArmModel, JointKind, LinkInertia, Placement
from derive.numbers import constant, inertia_problem, number_problem

MOVING = ("revolute", "continuous", "prismatic")
REFUSED = ("floating", "planar")
# 1.5707963267948966 is pi/2 to double precision: a multiple of pi/2 within this many ulps is that multiple.
_ULPS = 4


@dataclass(frozen=True)
class Snapped:
    """One angle of the file taken as a multiple of pi/2 because the caller asked (``snap``)."""

    where: str  # the element and attribute, e.g. "joint shoulder_lift_joint origin rpy[1]"
    value: float  # as written, rad
    snapped: float  # the multiple of pi/2 it became, rad


@dataclass(frozen=True)
class UrdfArm:
    """An ``ArmModel`` read from a URDF, and what the reading did to the file's chain."""

    model: ArmModel
    joints: tuple[str, ...]  # the moving joints, base to tip: the model's q1..qn
    base: str
    tip: str
    merged: tuple[str, ...]  # fixed (or locked) joints whose child links were merged into a body
    ignored: tuple[str, ...]  # links that do not move with the chain (upstream of the base, or on the base)
    snapped: tuple[Snapped, ...] = ()
    notes: tuple[str, ...] = field(default=())


class UrdfError(DescriptionError):
    """A URDF that the chain cannot hold or that is malformed; the message names the file and the element."""


def _fail(source: str, where: str, message: str) -> UrdfError:
    return UrdfError(f"{source}: {where}: {message}")


def _parse(text: str, source: str) -> Any:
    """The ``urdf_parser_py`` robot of ``text``; its warnings (unknown tags) are collected, not printed."""
    try:
        from urdf_parser_py import urdf as urdf_module
        from urdf_parser_py.xml_reflection import core
    except ImportError as exc:  # pragma: no cover - the derive extra installs it
        raise ImportError(f"reading a URDF needs urdfdom-py: pip install 'twor-sym[derive]' ({exc})") from None
    warnings: list[str] = []
    previous = core.on_error
    core.on_error = warnings.append
    try:
        # bytes: the lxml-based releases of the parser (urdfdom-py) refuse a str with an encoding declaration
        return urdf_module.URDF.from_xml_string(text.encode("utf-8"))
    except Exception as exc:  # the parser raises bare Exceptions, ParseErrors and XML errors
        message = " ".join(str(exc).split())
        raise UrdfError(f"{source}: not a URDF the parser accepts: {message[:300]}") from None
    finally:
        core.on_error = previous


def _number(source: str, where: str, value: Any) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise _fail(source, where, f"expected a number, got {value!r}") from None
    problem = number_problem(out)
    if problem:
        raise _fail(source, where, problem)
    return out


@dataclass
class _Reader:
    source: str
    snap: float | None
    snapped: list[Snapped] = field(default_factory=list)

    def angle(self, where: str, value: float) -> sp.Expr:
        """An angle: exact when a multiple of pi/2 to double precision, or within ``snap`` when asked."""
        quarter = round(value / (math.pi / 2))
        exact = quarter * math.pi / 2
        if abs(value - exact) <= _ULPS * math.ulp(max(abs(exact), 1.0)):
            return sp.Rational(quarter, 2) * sp.pi
        if self.snap is not None and abs(value - exact) <= self.snap:
            self.snapped.append(Snapped(where, value, exact))
            return sp.Rational(quarter, 2) * sp.pi
        return sp.Float(value)

    def origin(self, where: str, origin: Any) -> sp.Matrix:
        """The 4x4 transform of an ``<origin xyz rpy>`` (identity when absent)."""
        out = sp.eye(4)
        if origin is None:
            return out
        xyz = [_number(self.source, f"{where} origin xyz", v) for v in (origin.xyz or [0, 0, 0])]
        rpy = [_number(self.source, f"{where} origin rpy", v) for v in (origin.rpy or [0, 0, 0])]
        if len(xyz) != 3 or len(rpy) != 3:
            raise _fail(self.source, f"{where} origin", "xyz and rpy need 3 numbers each")
        r, p, y = (self.angle(f"{where} origin rpy[{k}]", v) for k, v in enumerate(rpy))
        out[:3, :3] = rz(y) * ry(p) * rx(r)
        out[:3, 3] = sp.Matrix([constant(v) for v in xyz])
        return out


def _axis_turn(source: str, where: str, axis: Any) -> sp.Matrix:
    """A 4x4 rotation ``R_u`` with ``R_u z = u`` for the joint axis ``u``: exact along a coordinate axis."""
    u = [_number(source, f"{where} axis", v) for v in (axis if axis is not None else [1.0, 0.0, 0.0])]
    norm = math.sqrt(sum(v * v for v in u))
    if len(u) != 3 or norm < 1e-9:
        raise _fail(source, f"{where} axis", f"{u} is not a direction: it needs 3 numbers, not all zero")
    u = [v / norm for v in u]
    out = sp.eye(4)
    exact = {
        (0, 0, 1): sp.eye(3),
        (0, 0, -1): rx(sp.pi),
        (1, 0, 0): ry(sp.pi / 2),
        (-1, 0, 0): ry(-sp.pi / 2),
        (0, 1, 0): rx(-sp.pi / 2),
        (0, -1, 0): rx(sp.pi / 2),
    }
    key = tuple(round(v) for v in u)
    if all(abs(v - k) <= 4 * math.ulp(1.0) for v, k in zip(u, key)) and key in exact:
        out[:3, :3] = exact[key]  # type: ignore[index]
        return out
    # Rodrigues: turn z onto u about z x u
    kx, ky = -u[1], u[0]
    s = math.hypot(kx, ky)
    c = u[2]
    kx, ky = kx / s, ky / s
    k = sp.Matrix([[0, 0, ky], [0, 0, -kx], [-ky, kx, 0]])
    rot = sp.eye(3) + sp.Float(s) * k + sp.Float(1 - c) * k * k
    out[:3, :3] = rot.applyfunc(lambda e: sp.Float(float(e)) if e != 0 else sp.S.Zero)
    return out


@dataclass
class _Body:
    """The inertia gathered into one moving body, in its joint frame: mass, first moment, inertia about the origin."""

    mass: sp.Expr = sp.S.Zero
    first: sp.Matrix = field(default_factory=lambda: sp.zeros(3, 1))
    inertia: sp.Matrix = field(default_factory=lambda: sp.zeros(3, 3))

    def add(self, mass: sp.Expr, com: sp.Matrix, inertia: sp.Matrix) -> None:
        """Add a rigid part: its mass, centre of mass and inertia about its centre of mass, in this body's frame."""
        self.mass += mass
        self.first += mass * com
        self.inertia += inertia + mass * ((com.T * com)[0, 0] * sp.eye(3) - com * com.T)

    def link(self) -> LinkInertia:
        """The body's mass, centre of mass and inertia about the centre of mass (the model's link)."""
        if self.mass == 0:
            com = sp.zeros(3, 1)
        else:
            com = self.first / self.mass
        about = self.inertia - self.mass * ((com.T * com)[0, 0] * sp.eye(3) - com * com.T)
        about = (about + about.T) / 2
        clean = about.applyfunc(lambda e: sp.S.Zero if e.is_Float and abs(e) < 1e-15 else e)
        return LinkInertia(self.mass, sp.ImmutableMatrix(com), sp.ImmutableMatrix(clean))


def _model_name(name: str) -> str:
    """The robot's name as a model name: lower case, letters, digits and '_', not a name the code uses itself."""
    clean = re.sub(r"[^a-z0-9_]", "_", name.lower()).strip("_")
    if not clean or not clean[0].isalpha():
        clean = "arm_" + clean
    clean = clean[:36]
    return clean + "_arm" if RESERVED.match(clean) else clean


def load_urdf(
    path: str | Path,
    *,
    base: str | None = None,
    tip: str | None = None,
    locks: dict[str, float] | None = None,
    snap: float | None = None,
    name: str | None = None,
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81),
) -> UrdfArm:
    """Read the URDF file ``path`` into the arm from ``base`` to ``tip`` (see the module docstring).

    ``locks`` holds joints at values (rad or m): each becomes fixed there. ``snap`` (rad) takes angles within it
    of a multiple of pi/2 as that multiple. ``name`` is the model's name (default: the robot's, made an
    identifier). Raises ``UrdfError`` naming the element for what a serial chain cannot hold.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise UrdfError(f"{path}: cannot read the URDF file: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise UrdfError(f"{path}: not UTF-8 text; a URDF is XML") from None
    return parse_urdf(text, str(path), base=base, tip=tip, locks=locks, snap=snap, name=name, gravity=gravity)


def parse_urdf(
    text: str,
    source: str = "<urdf>",
    *,
    base: str | None = None,
    tip: str | None = None,
    locks: dict[str, float] | None = None,
    snap: float | None = None,
    name: str | None = None,
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81),
) -> UrdfArm:
    """``load_urdf`` of the text of a URDF; ``source`` names it in errors."""
    if snap is not None and not 0 <= snap <= 0.1:
        raise UrdfError(f"{source}: snap {snap} rad is outside the allowed range 0 to 0.1 rad")
    if name is not None and (not NAME.match(name) or RESERVED.match(name)):
        raise UrdfError(
            f"{source}: name {name!r}: a model name is a lower-case identifier ([a-z][a-z0-9_]*, at most 40 "
            "characters) that the generated code does not use itself"
        )
    robot = _parse(text, source)
    locks = dict(locks or {})
    joints = {j.name: j for j in robot.joints}
    links = {link.name: link for link in robot.links}
    for j in locks:
        if j not in joints:
            raise _fail(source, f"lock {j}", f"no joint of that name; joints: {', '.join(sorted(joints))}")
    children: dict[str, list[Any]] = {}
    parent_of: dict[str, Any] = {}
    for j in robot.joints:
        if j.parent not in links or j.child not in links:
            raise _fail(source, f"joint {j.name}", f"joins {j.parent} to {j.child}, but a link is not defined")
        if j.child in parent_of:
            raise _fail(source, f"link {j.child}", "is the child of two joints; a URDF is a tree")
        parent_of[j.child] = j
        children.setdefault(j.parent, []).append(j)
    roots = [n for n in links if n not in parent_of]
    if len(roots) != 1:
        raise _fail(source, "robot", f"needs exactly one root link, found {len(roots)}: {', '.join(roots[:5])}")
    base = base if base is not None else roots[0]
    if base not in links:
        raise _fail(source, f"base {base}", f"no link of that name; links: {', '.join(sorted(links))}")

    def moves(j: Any) -> bool:
        return j.type in MOVING and j.name not in locks

    def subtree_moves(link: str) -> bool:
        return any(moves(j) or subtree_moves(j.child) for j in children.get(link, []))

    if tip is None:
        tip = base
        while True:
            moving = [j for j in children.get(tip, []) if moves(j) or subtree_moves(j.child)]
            if len(moving) > 1:
                ends = ", ".join(j.child for j in moving)
                raise _fail(
                    source,
                    f"link {tip}",
                    f"the chain branches into {ends}: choose the tip (--tip LINK) and lock the other branch's joints "
                    "(--lock JOINT=VALUE)",
                )
            if moving:
                tip = moving[0].child
                continue
            fixed = children.get(tip, [])
            if len(fixed) == 1:
                tip = fixed[0].child
                continue
            break
    if tip not in links:
        raise _fail(source, f"tip {tip}", f"no link of that name; links: {', '.join(sorted(links))}")
    chain: list[Any] = []
    link = tip
    while link != base:
        if link not in parent_of:
            raise _fail(source, f"tip {tip}", f"is not below the base link {base}")
        chain.append(parent_of[link])
        link = parent_of[link].parent
    chain.reverse()
    on_chain = {base, *(j.child for j in chain)}
    reader = _Reader(source, snap)

    # The chain, base to tip: each moving joint opens a body; fixed and locked joints, and branches whose joints
    # are fixed or locked, add to the current one. ``to_link`` is the current URDF link's frame in the body's.
    bodies: list[_Body] = []
    placements: list[Placement] = []
    names: list[str] = []
    limits: list[tuple[float, float]] = []
    velocity: list[float] = []
    effort: list[float] = []
    merged: list[str] = []
    folded: set[str] = set()
    to_link = sp.eye(4)

    def fold(link_name: str, transform: sp.Matrix, body: _Body | None) -> None:
        """Add ``link_name``'s inertial (its frame at ``transform`` in the body's) and its off-chain branches.

        Without a body (the base, and links fixed to it) nothing moves: the link and its branches are not modelled.
        """
        if body is None:
            return
        folded.add(link_name)
        inertial = links[link_name].inertial
        if inertial is not None:
            where = f"link {link_name} inertial"
            mass = _number(source, f"{where} mass", inertial.mass if inertial.mass is not None else 0.0)
            if mass < 0:
                raise _fail(source, f"{where} mass", f"{mass} must be >= 0 (kg)")
            frame = transform * reader.origin(where, inertial.origin)
            i = inertial.inertia
            values = {
                k: _number(source, f"{where} inertia {k}", getattr(i, k, 0.0) if i else 0.0)
                for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
            }
            tensor = sp.Matrix(
                [
                    [values["ixx"], values["ixy"], values["ixz"]],
                    [values["ixy"], values["iyy"], values["iyz"]],
                    [values["ixz"], values["iyz"], values["izz"]],
                ]
            ).applyfunc(lambda e: constant(float(e)))
            _check_inertia(source, where, tensor)
            rot = frame[:3, :3]
            body.add(constant(mass), frame[:3, 3], rot * tensor * rot.T)
        for j in children.get(link_name, []):
            if j.child in on_chain:
                continue
            if moves(j):
                raise _fail(
                    source,
                    f"joint {j.name}",
                    f"({j.type}) is on a branch off the chain {base} -> {tip}: lock it (--lock {j.name}=VALUE) "
                    "or choose a tip beyond it",
                )
            if j.type in REFUSED:
                raise _fail(source, f"joint {j.name}", f"is {j.type}; a serial chain holds no {j.type} joints")
            merged.append(j.name)
            fold(j.child, transform * _fixed(j), body)

    def _fixed(j: Any) -> sp.Matrix:
        """A fixed or locked joint's transform, parent link to child link."""
        where = f"joint {j.name}"
        t = reader.origin(where, j.origin)
        if j.type in MOVING:  # locked
            value = locks[j.name]
            if not math.isfinite(value):
                raise _fail(source, f"lock {j.name}", f"{value} is not finite")
            turn = _axis_turn(source, where, j.axis)
            if j.type == "prismatic":
                motion = sp.eye(4)
                motion[2, 3] = constant(value)
            else:
                motion = sp.eye(4)
                motion[:3, :3] = rz(reader.angle(f"lock {j.name}", value))
            t = t * turn * motion * turn.T
        return t

    body: _Body | None = None
    for j in chain:
        where = f"joint {j.name}"
        if j.type in REFUSED:
            raise _fail(
                source, where, f"is {j.type}; a serial chain holds only revolute, continuous and prismatic joints"
            )
        if j.mimic is not None and j.name not in locks and j.type in MOVING:
            raise _fail(
                source, where, f"mimics {j.mimic.joint}; lock it (--lock {j.name}=VALUE): a chain joint moves alone"
            )
        if j.type not in MOVING and j.type != "fixed":
            raise _fail(source, where, f"type {j.type!r}; allowed: revolute, continuous, prismatic, fixed")
        if not moves(j):
            to_link = to_link * _fixed(j)
            if body is not None:
                merged.append(j.name)
            fold(j.child, to_link, body)
            continue
        turn = _axis_turn(source, where, j.axis)
        fixed = to_link * reader.origin(where, j.origin) * turn
        kind: JointKind = "prismatic" if j.type == "prismatic" else "revolute"
        q = sp.Symbol(f"q{len(placements) + 1}", real=True)
        placements.append(
            Placement(
                rotation=sp.ImmutableMatrix(fixed[:3, :3]),
                translation=sp.ImmutableMatrix(fixed[:3, 3]),
                theta=q if kind == "revolute" else sp.S.Zero,
                d=q if kind == "prismatic" else sp.S.Zero,
                joint=kind,
            )
        )
        names.append(j.name)
        limits.append(_joint_limits(source, j))
        velocity.append(_positive(source, f"{where} limit velocity", j.limit.velocity if j.limit else None))
        effort.append(_positive(source, f"{where} limit effort", j.limit.effort if j.limit else None))
        body = _Body()
        bodies.append(body)
        to_link = turn.T
        fold(j.child, to_link, body)
    if not placements:
        raise _fail(source, f"chain {base} -> {tip}", "holds no moving joint")
    if len(placements) > MAX_JOINTS:
        raise _fail(source, f"chain {base} -> {tip}", f"has {len(placements)} moving joints; at most {MAX_JOINTS}")
    ignored = sorted(set(links) - folded)
    model = ArmModel(
        name=_model_name(name or robot.name or Path(source).stem),
        title=str(robot.name or "arm") + " (URDF)",
        dh=tuple(placements),
        links=tuple(b.link() for b in bodies),
        gravity=sp.ImmutableMatrix([constant(float(g)) for g in gravity]),
        params=(),
        defaults=(),
        param_docs=(),
        convention="general",
        method="newton_euler",
        joint_limits=tuple(limits),
        velocity_limits=tuple(velocity),
        effort_limits=tuple(effort),
        tool=sp.ImmutableMatrix(to_link),
        joint_names=tuple(names),
    )
    return UrdfArm(model, tuple(names), base, tip, tuple(merged), tuple(ignored), tuple(reader.snapped))


def _joint_limits(source: str, j: Any) -> tuple[float, float]:
    if j.type == "continuous" or j.limit is None:
        return (-math.inf, math.inf)
    lo = _number(source, f"joint {j.name} limit lower", j.limit.lower if j.limit.lower is not None else 0.0)
    hi = _number(source, f"joint {j.name} limit upper", j.limit.upper if j.limit.upper is not None else 0.0)
    if lo == hi == 0.0:
        return (-math.inf, math.inf)  # URDF's default for a limit without bounds
    if not lo < hi:
        raise _fail(source, f"joint {j.name} limit", f"lower {lo} must be below upper {hi}")
    return (lo, hi)


def _positive(source: str, where: str, value: Any) -> float:
    """A velocity or effort limit: infinite when absent or 0 (URDF's way of writing none)."""
    if value is None:
        return math.inf
    v = _number(source, where, value)
    if v < 0:
        raise _fail(source, where, f"{v} must be >= 0 (0 or absent: no limit)")
    return v if v > 0 else math.inf


def _check_inertia(source: str, where: str, tensor: sp.Matrix) -> None:
    """A URDF inertia must be positive semi-definite (a physical body's: the derivation refuses others)."""
    problem = inertia_problem(tensor, triangle=False)
    if problem:
        raise _fail(source, where, problem)


def pose_change(exact: ArmModel, snapped: ArmModel, samples: int = 1000) -> tuple[float, float]:
    """How far snapping moved the tool: the largest position (m) and orientation (rad) change at random states.

    The states are uniform within the joint limits (within (-pi, pi] for an unlimited revolute joint, +-1 m for an
    unlimited prismatic one).
    """
    import numpy as np

    rng = np.random.default_rng(0)
    moved = turned = 0.0
    for _ in range(samples):
        q = []
        for (lo, hi), row in zip(exact.joint_limits, exact.dh):
            wide = math.pi if row.joint == "revolute" else 1.0
            q.append(rng.uniform(max(lo, -wide), min(hi, wide)))
        a, b = numeric_pose(exact, q), numeric_pose(snapped, q)
        moved = max(moved, float(np.linalg.norm(a[:3, 3] - b[:3, 3])))
        relative = a[:3, :3].T @ b[:3, :3]
        axis = np.array(
            [relative[2, 1] - relative[1, 2], relative[0, 2] - relative[2, 0], relative[1, 0] - relative[0, 1]]
        )
        angle = math.atan2(float(np.linalg.norm(axis)) / 2, (float(np.trace(relative)) - 1) / 2)
        turned = max(turned, angle)
    return moved, turned
