"""A modified D-H table read off a chain of general joint placements (a URDF's), and its description file.

Every serial chain of revolute and prismatic joints has a modified D-H table (Khalil and Kleinfinger 1986; Craig's
convention): ``A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``, frame ``i`` on joint ``i``'s axis, its x axis
along the common normal to the next axis. What the table cannot hold goes into two constant transforms, which a
description file carries: ``base`` (frame 0 in the world frame) and ``tool`` (the end effector in frame ``n``).
The choices where the table is not unique, so that the output is the same for the same chain:

* frame 0 has its z axis on joint 1's axis and its origin at the foot of the world origin on it, its x axis the
  world x axis made normal to z (the world y axis when x is along z): for an arm whose first axis is the world z
  axis, frame 0 is the world frame and ``base`` the identity, as in the published tables;
* x_i's sign keeps theta_i's offset within +-90 degrees (0 where it can), so ``a`` may be negative;
* where two consecutive axes are parallel, the common normal is taken through the point the previous normal
  reached (so ``d = 0`` there, and the length along the parallel axes is carried by the last of them); where they
  intersect, x is along ``z_{i-1} x z_i`` and ``a = 0``; on coincident axes x is kept; frame ``n`` has ``d_n = 0`` and
  ``theta_n``'s offset 0, its x axis that of frame ``n-1``;
* the joint directions and zero positions are those of the chain, so ``q`` means what it means in the URDF; a
  published table may differ from this one in the sign of an ``a``, an ``alpha`` or a ``d``, in the zero offsets,
  and where its frames sit on parallel axes; the torques are the same.

The tests of parallel and intersecting axes are exact where the chain's numbers are (multiples of pi/2, integers),
and within ``TOL`` (relative to the arm's size) where they are floats. The link inertias are moved into the D-H
frames exactly (``I' = R I R^T``, ``c' = R c + t``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import sympy as sp

from derive.frames import rx, rz, transform
from derive.model import ArmModel, InvalidArgumentError, Placement

TOL = 1e-12  # a float this small, relative to the arm's size (at least 1 m), is taken as zero
MARKER = "# written by twor-sym dh"


@dataclass(frozen=True)
class DHRowValues:
    """One row of the table: ``a_{i-1}`` (m), ``alpha_{i-1}`` (rad), ``d_i`` and ``theta_i`` at ``q_i = 0``."""

    joint: str  # the chain's joint name
    kind: str  # "revolute" or "prismatic"
    a: sp.Expr
    alpha: sp.Expr
    d: sp.Expr
    theta: sp.Expr


@dataclass(frozen=True)
class DHTable:
    """The modified D-H table of a chain, its base and tool transforms, and its links in the D-H frames."""

    chain: ArmModel
    rows: tuple[DHRowValues, ...]
    base: sp.Matrix  # frame 0 in the world frame, 4x4
    tool: sp.Matrix  # the end effector in frame n, 4x4
    coms: tuple[sp.Matrix, ...]  # each link's centre of mass in its D-H frame, m
    inertias: tuple[sp.Matrix, ...]  # each link's inertia about its centre of mass, D-H frame axes, kg m^2


def _vec(*v: sp.Expr) -> sp.Matrix:
    return sp.Matrix(v)


def _dot(a: sp.Matrix, b: sp.Matrix) -> sp.Expr:
    return sp.expand((a.T * b)[0, 0])


def _cross(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    return a.cross(b).applyfunc(sp.expand)


class _Numbers:
    """Zero tests and round-off cleaning at one scale: exact on exact numbers, within ``TOL * scale`` on floats."""

    def __init__(self, scale: float) -> None:
        self.scale = max(1.0, scale)

    def zero(self, e: sp.Expr) -> bool:
        e = sp.expand(e)
        if e.atoms(sp.Float):
            return abs(float(e)) <= TOL * self.scale
        return bool(e == 0 or sp.simplify(e) == 0)

    def clean(self, e: sp.Expr) -> sp.Expr:
        """``e`` with round-off zeroed; a float that is exactly -1, 0 or 1 (a direction along an axis) is exact."""
        e = sp.expand(e)
        if self.zero(e):
            return sp.S.Zero
        if isinstance(e, sp.Float) and float(e) in (-1.0, 1.0):
            return sp.Integer(int(float(e)))
        return e

    def vector(self, v: sp.Matrix) -> sp.Matrix:
        return v.applyfunc(self.clean)

    def unit(self, v: sp.Matrix) -> sp.Matrix:
        norm = sp.sqrt(_dot(v, v))
        return self.vector(v / norm)

    def small(self, v: sp.Matrix) -> bool:
        return all(self.zero(e) for e in v)


def _common_normal(
    num: _Numbers, point: sp.Matrix, u: sp.Matrix, other: sp.Matrix, v: sp.Matrix
) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix | None]:
    """The common normal of the axis (``point``, ``u``) and the axis (``other``, ``v``), both unit directions.

    Returns its foot on the first axis, its foot on the second, and its direction (``None`` where the axes
    coincide). Parallel axes: the normal through ``point``.
    """
    c = _cross(u, v)
    if not num.small(c):
        w = point - other
        b, d, e = _dot(u, v), _dot(u, w), _dot(v, w)
        den = 1 - b**2
        s, t = (b * e - d) / den, (e - b * d) / den
        foot, far = num.vector(point + u * s), num.vector(other + v * t)
        if num.small(far - foot):
            return foot, foot, num.unit(c)  # intersecting axes: a = 0, x along z_{i-1} x z_i
        return foot, far, num.unit(far - foot)
    far = num.vector(other + v * _dot(point - other, v))
    if num.small(far - point):
        return point, point, None
    return point, far, num.unit(far - point)


def _angle(num: _Numbers, y: sp.Expr, x: sp.Expr) -> sp.Expr:
    y, x = num.clean(y), num.clean(x)
    if x.atoms(sp.Float) or y.atoms(sp.Float):
        return sp.Float(math.atan2(float(y), float(x)))
    return sp.atan2(y, x)


def _frame(x: sp.Matrix, z: sp.Matrix, origin: sp.Matrix) -> sp.Matrix:
    return transform(sp.Matrix.hstack(x, _cross(z, x), z), origin)


def _inverse(t: sp.Matrix) -> sp.Matrix:
    r = t[:3, :3].T
    return transform(r, -r * t[:3, 3])


def dh_table(chain: ArmModel) -> DHTable:
    """The modified D-H table of ``chain`` (general placements with no parameters), as the module docstring says."""
    if chain.convention != "general":
        raise InvalidArgumentError(f"{chain.name} is already a D-H table ({chain.convention})")
    symbols = set(chain.base.free_symbols) | set(chain.tool.free_symbols)
    for row in chain.dh:
        assert isinstance(row, Placement)
        symbols |= row.rotation.free_symbols | row.translation.free_symbols
    if symbols - set(chain.q):
        raise InvalidArgumentError(f"{chain.name}: a D-H table is read off a chain of numbers, not of parameters")
    at_zero = {q: 0 for q in chain.q}
    world, t = [], sp.Matrix(chain.base)
    for row in chain.dh:
        assert isinstance(row, Placement)
        theta, d = sp.sympify(row.theta).xreplace(at_zero), sp.sympify(row.d).xreplace(at_zero)
        motion = transform(rz(theta), _vec(0, 0, d))
        t = (t * transform(row.rotation, row.translation) * motion).applyfunc(sp.expand)
        world.append(t)
    scale = max([1.0] + [abs(float(e)) for w in world for e in w[:3, 3]])
    num = _Numbers(scale)
    world = [w.applyfunc(num.clean) for w in world]
    z = [w[:3, 2] for w in world]
    p = [w[:3, 3] for w in world]
    n = chain.n

    # frame 0: z on axis 1, at the foot of the world origin, x the world x made normal to z
    z0 = z[0]
    o0 = num.vector(p[0] - z0 * _dot(p[0], z0))
    x0 = None
    for guess in (_vec(1, 0, 0), _vec(0, 1, 0)):
        x = guess - z0 * _dot(guess, z0)
        if not num.small(x):
            x0 = num.unit(x)
            break
    assert x0 is not None
    frames = [_frame(x0, z0, o0)]
    x_prev, z_prev, o_prev, landing = x0, z0, o0, o0
    rows = []
    for i in range(n):
        if i + 1 < n:
            foot, far, x = _common_normal(num, landing, z[i], p[i + 1], z[i + 1])
            x = x if x is not None else x_prev
            if not num.zero(_dot(x, x_prev)) and _dot(x, x_prev) < 0:
                x = -x  # the sign that keeps theta_i's offset within 90 degrees (a may then be negative)
        else:
            foot, far, x = landing, landing, x_prev
        zi = z[i]
        row = chain.dh[i]
        alpha = _angle(num, _dot(_cross(z_prev, zi), x_prev), _dot(z_prev, zi))
        a = num.clean(_dot(landing - o_prev, x_prev))
        theta = _angle(num, _dot(_cross(x_prev, x), zi), _dot(x_prev, x))
        d = num.clean(_dot(foot - landing, zi))
        rows.append(DHRowValues(chain.joint_names[i], row.joint, a, alpha, d, theta))
        frames.append(_frame(x, zi, foot))
        x_prev, z_prev, o_prev, landing = x, zi, foot, far
    coms, inertias = [], []
    for i, link in enumerate(chain.links):
        to_dh = _inverse(frames[i + 1]) * world[i]
        r, shift = to_dh[:3, :3], to_dh[:3, 3]
        coms.append(num.vector(r * link.com + shift))
        tensor = (r * link.inertia * r.T).applyfunc(sp.expand)
        size = max([1e-300] + [abs(float(e)) for e in tensor])
        inertias.append(tensor.applyfunc(lambda e, size=size: sp.S.Zero if abs(float(e)) <= TOL * size else e))
    tool = (_inverse(frames[-1]) * world[-1] * sp.Matrix(chain.tool)).applyfunc(num.clean)
    table = DHTable(chain, tuple(rows), frames[0], tool, tuple(coms), tuple(inertias))
    _check(table, frames, num)
    return table


def _check(table: DHTable, frames: list[sp.Matrix], num: _Numbers) -> None:
    """Each D-H frame is the previous one moved by its row, to round-off: the construction's own check."""
    for i, row in enumerate(table.rows):
        step = (
            transform(rx(row.alpha), _vec(0, 0, 0))
            * transform(sp.eye(3), _vec(row.a, 0, 0))
            * transform(rz(row.theta), _vec(0, 0, row.d))
        )
        error = (frames[i] * step - frames[i + 1]).applyfunc(lambda e: abs(float(e)))
        worst = max(error)
        if worst > 1e-9 * num.scale:
            raise AssertionError(f"D-H row {i + 1} misses its frame by {worst:.3g}")


def _number(e: sp.Expr) -> str:
    value = float(e)
    return "0.0" if value == 0 else repr(value)


def _angle_text(e: sp.Expr) -> str:
    """An angle for the description file: ``{ deg = 90 }`` where it is an exact rational multiple of pi."""
    ratio = sp.nsimplify(e / sp.pi) if not e.atoms(sp.Float) else None
    if ratio is not None and ratio.is_Rational:
        deg = ratio * 180
        return "0.0" if deg == 0 else f"{{ deg = {int(deg) if deg.is_Integer else float(deg)!r} }}"
    return _number(e)


def _rpy(rotation: sp.Matrix) -> list[str]:
    """Roll, pitch, yaw of a rotation (``R = Rz(y) Ry(p) Rx(r)``), exact where the rotation is."""
    r = rotation
    exact = not any(e.atoms(sp.Float) for e in r)

    def atan2(y: sp.Expr, x: sp.Expr) -> sp.Expr:
        return sp.atan2(y, x) if exact else sp.Float(math.atan2(float(y), float(x)))

    pitch = atan2(-r[2, 0], sp.sqrt(r[0, 0] ** 2 + r[1, 0] ** 2))
    if float(sp.sqrt(r[0, 0] ** 2 + r[1, 0] ** 2)) > 1e-12:
        roll, yaw = atan2(r[2, 1], r[2, 2]), atan2(r[1, 0], r[0, 0])
    else:  # pitch +-90 degrees: the yaw is taken as 0
        roll, yaw = atan2(-r[1, 2], r[1, 1]), sp.S.Zero
    return [_angle_text(sp.nsimplify(a) if exact else a) for a in (roll, pitch, yaw)]


def _transform_text(key: str, t: sp.Matrix) -> str:
    xyz = ", ".join(_number(e) for e in t[:3, 3])
    return f"{key} = {{ xyz = [{xyz}], rpy = [{', '.join(_rpy(t[:3, :3]))}] }}"


def description_text(table: DHTable, source: str) -> str:
    """The description file (TOML) of ``table``: reading it gives the chain's dynamics (``source`` names the file)."""
    chain = table.chain
    title = f"{chain.title} (modified D-H)"[:200]
    lines = [
        f"{MARKER} from {json.dumps(source)}: a modified D-H table (Khalil-Kleinfinger, Craig),",
        "# A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i); a row holds a_{i-1}, alpha_{i-1}, d_i, theta_i.",
        "# The joints turn and slide as in the URDF; base is frame 0 in the world frame, tool the end effector in",
        "# frame n; each link's mass, centre of mass and inertia are in its D-H frame.",
        f"name = {json.dumps(chain.name)}",
        f"title = {json.dumps(title)}",
        'convention = "modified"',
        'inertia_check = "psd"  # as a URDF: positive semi-definite inertias',
        f"gravity = [{', '.join(_number(g) for g in chain.gravity)}]",
    ]
    if table.base != sp.eye(4):
        lines.append(_transform_text("base", table.base))
    if table.tool != sp.eye(4):
        lines.append(_transform_text("tool", table.tool))
    keys = ("xx", "yy", "zz", "xy", "xz", "yz")
    spots = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
    for i, row in enumerate(table.rows):
        link = chain.links[i]
        lo, hi = chain.joint_limits[i]
        lines += ["", "[[joint]]", f"# {json.dumps(row.joint)}"]
        if row.kind == "prismatic":
            lines.append('type = "prismatic"')
        lines += [
            f"a = {_number(row.a)}",
            f"alpha = {_angle_text(row.alpha)}",
            f"d = {_number(row.d)}",
            f"theta = {_angle_text(row.theta)}",
            f"mass = {_number(link.mass)}",
            f"com = [{', '.join(_number(c) for c in table.coms[i])}]",
            "inertia = { "
            + ", ".join(f"{k} = {_number(table.inertias[i][r, c])}" for k, (r, c) in zip(keys, spots))
            + " }",
        ]
        if math.isfinite(lo) and math.isfinite(hi):
            lines.append(f"limits = [{lo!r}, {hi!r}]")
        if math.isfinite(chain.velocity_limits[i]):
            lines.append(f"velocity_limit = {chain.velocity_limits[i]!r}")
        if math.isfinite(chain.effort_limits[i]):
            lines.append(f"effort_limit = {chain.effort_limits[i]!r}")
    return "\n".join(lines) + "\n"


def table_text(table: DHTable) -> str:
    """The table as a person reads it: one row per joint, angles in degrees, and the base and tool transforms."""
    head = (
        f"{'i':>2}  {'joint':<24} {'type':<9} {'a_{i-1} m':>12} {'alpha_{i-1} deg':>16} {'d_i m':>12} "
        f"{'theta_i deg':>12}"
    )
    out = [
        "modified D-H: A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i); theta_i (revolute) or d_i (prismatic)"
        " is the joint variable plus the value shown",
        head,
    ]
    for i, r in enumerate(table.rows, start=1):
        name = r.joint if r.joint.isprintable() else repr(r.joint)
        out.append(
            f"{i:>2}  {name[:24]:<24} {r.kind:<9} {float(r.a):>12.6g} {math.degrees(float(r.alpha)):>16.6g} "
            f"{float(r.d):>12.6g} {math.degrees(float(r.theta)):>12.6g}"
        )
    for key, t in (("base (frame 0 in the world)", table.base), ("tool (end effector in frame n)", table.tool)):
        xyz = ", ".join(f"{float(e):.6g}" for e in t[:3, 3])
        out.append(f"{key}: xyz [{xyz}] m, rpy [{', '.join(_rpy(t[:3, :3]))}] (rad, or deg where shown)")
    return "\n".join(out)
