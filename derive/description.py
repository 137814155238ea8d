"""Robot description files: a TOML file a user writes, read into an ``ArmModel``.

The file is parsed with ``tomllib`` (``tomli`` on Python 3.10) and every value is checked here; nothing in it is
ever passed to ``eval``, ``sympify`` or ``pickle``. A number in the file is one of

* a plain number, in SI units (m, rad, kg, kg m^2, m/s^2): folded into the generated code;
* ``{ deg = 90 }`` for an angle in degrees (kept exact: ``cos(90 deg)`` is exactly 0 in the derivation);
* ``{ symbol = "l2", value = 0.4318 }`` (or ``deg = ...`` instead of ``value`` for an angle): a named parameter,
  an input of the generated functions (``params``) with that default, so one generation serves a family of arms.

Optional top-level ``base`` and ``tool`` transforms (``{ xyz = [...], rpy = [...] }``, m and rad, URDF's
``R = Rz(yaw) Ry(pitch) Rx(roll)``) place frame 0 in the world frame and the end effector in frame ``n``.

A plain angle in radians within 1e-12 of a multiple of pi/2 is taken as that multiple exactly, so that a table
written with ``alpha = 1.5707963267948966`` gets the exact zeros a table with ``{ deg = 90 }`` gets.

Errors are ``DescriptionError`` (a ``ValueError``) naming the file, the key and what is allowed.
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import sympy as sp

from derive.frames import rx, ry, rz, transform
from derive.model import ArmModel, Bound, DHRow, LinkInertia
from derive.names import reserved_reason
from derive.numbers import constant, inertia_problem, number_problem
from twor_sym.errors import TworSymError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

MAX_JOINTS = 7
NAME = re.compile(r"^[a-z][a-z0-9_]{0,39}$")
SYMBOL = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,31}$")
# Names the generated code uses itself: joint variables, temporaries, modules and C keywords.
RESERVED = re.compile(
    r"^((q|dq|ddq|tau|x|t|tr|s|c|p)\d*|params|out|np|ca|math|pi|e|I|E|inf|nan|int|double|float|const|"
    r"return|if|else|for|while|do|void|char|long|short|signed|unsigned|static|struct|union|enum|sizeof|"
    r"auto|register|extern|volatile|switch|case|default|break|continue|goto|typedef|restrict|inline|"
    r"and|or|not|in|is|lambda|def|class|import|from|as|with|try|except|finally|raise|pass|yield|del|"
    r"global|nonlocal|assert|None|True|False|count|base|m|i)$"
)
JOINT_KEYS = {"type", "a", "alpha", "d", "theta", "mass", "com", "inertia", "limits", "velocity_limit", "effort_limit"}
INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")
TOP_KEYS = {"name", "title", "convention", "gravity", "joint", "method", "inertia_check", "base", "tool"}


class DescriptionError(TworSymError):
    """A robot description file is malformed; the message names the file, the key and what is allowed."""


@dataclass
class _Reader:
    """Reads values of one file, collecting the named symbols it declares."""

    source: str
    model: str = ""
    symbols: dict[str, tuple[sp.Symbol, float, str, Bound]] = field(default_factory=dict)
    docs: dict[str, str] = field(default_factory=dict)

    def fail(self, key: str, message: str) -> DescriptionError:
        return DescriptionError(f"{self.source}: {key}: {message}")

    def number(self, key: str, raw: Any, unit: str, bound: Bound = "finite", angle: bool = False) -> sp.Expr:
        """One number of the file as a SymPy expression (a folded constant, or a declared symbol)."""
        allowed = 'a number, { deg = ... } for an angle, or { symbol = "name", value = ... }'
        if isinstance(raw, dict):
            extra = set(raw) - {"symbol", "value", "deg", "doc"}
            if extra:
                raise self.fail(key, f"unknown keys {sorted(extra)}; allowed: symbol, value, deg, doc")
            if "deg" in raw and "value" in raw:
                raise self.fail(key, "give value (SI) or deg, not both")
            if "deg" in raw and not angle:
                raise self.fail(key, f"deg is only for angles; this value is in {unit}")
            if "deg" not in raw and "value" not in raw:
                raise self.fail(key, f"a table needs value or deg; allowed: {allowed}")
            degrees = "deg" in raw
            value = self._real(key, raw["deg"] if degrees else raw["value"])
            if "symbol" not in raw:
                if not degrees:
                    raise self.fail(key, f"a table without symbol needs deg; allowed: {allowed}")
                return _degrees(value)
            name = raw["symbol"]
            doc = raw.get("doc", "")
            if not isinstance(doc, str) or len(doc) > 500:
                raise self.fail(key, "doc must be a string of at most 500 characters")
            return self._symbol(key, name, math.radians(value) if degrees else value, unit, bound, doc)
        value = self._real(key, raw)
        if bound == "positive" and value <= 0:
            raise self.fail(key, f"{value} must be > 0 ({unit})")
        if bound == "nonnegative" and value < 0:
            raise self.fail(key, f"{value} must be >= 0 ({unit})")
        return _radians(value) if angle else constant(value)

    def _real(self, key: str, raw: Any) -> float:
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise self.fail(key, f"expected a number, got {type(raw).__name__} {raw!r}")
        value = float(raw)
        problem = number_problem(value)
        if problem:
            raise self.fail(key, problem)
        return value

    def _symbol(self, key: str, name: Any, value: float, unit: str, bound: Bound, doc: str) -> sp.Symbol:
        if not isinstance(name, str) or not SYMBOL.match(name):
            raise self.fail(
                key,
                f"symbol {name!r} is not allowed: a name of letters, digits and '_', starting with a letter, at "
                "most 32 characters",
            )
        why = reserved_reason(name, self.model)
        if why is not None:
            raise self.fail(key, f"symbol {name!r} is {why}; the generated code uses it itself: choose another name")
        if bound == "positive" and value <= 0:
            raise self.fail(key, f"the default {value} of {name} must be > 0 ({unit})")
        if bound == "nonnegative" and value < 0:
            raise self.fail(key, f"the default {value} of {name} must be >= 0 ({unit})")
        if name in self.symbols:
            sym, old, old_unit, _ = self.symbols[name]
            if old != value or old_unit != unit:
                raise self.fail(key, f"symbol {name} is declared again with {value} {unit} (first {old} {old_unit})")
            return sym
        sym = sp.Symbol(name, real=True)
        self.symbols[name] = (sym, value, unit, bound)
        self.docs[name] = doc or f"{key}, {unit}"
        return sym


def _degrees(value: float) -> sp.Expr:
    """An angle typed in degrees, exact: ``90 -> pi/2``."""
    return sp.Rational(repr(value)) * sp.pi / 180 if value else sp.S.Zero


def _radians(value: float) -> sp.Expr:
    """An angle in radians; within 1e-12 of a multiple of pi/2 it is taken as that multiple exactly."""
    quarter = round(value / (math.pi / 2))
    if abs(value - quarter * math.pi / 2) <= 1e-12:
        return sp.Rational(quarter, 2) * sp.pi
    return sp.Float(value)


def load_description(path: str | Path) -> ArmModel:
    """Read the robot description file ``path`` (TOML) into an ``ArmModel``; see the module docstring."""
    path = Path(path)
    try:
        text = path.read_bytes()
    except OSError as exc:
        raise DescriptionError(f"{path}: cannot read the description file: {exc.strerror}") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise DescriptionError(f"{path}: not UTF-8 text; a description file is TOML") from None
    except tomllib.TOMLDecodeError as exc:
        raise DescriptionError(f"{path}: not valid TOML: {exc}") from None
    return parse_description(data, str(path))


def parse_description(data: dict[str, Any], source: str = "<description>") -> ArmModel:
    """An ``ArmModel`` from the parsed TOML table ``data``; ``source`` names it in errors."""
    r = _Reader(source)
    extra = set(data) - TOP_KEYS
    if extra:
        raise r.fail(str(sorted(extra)[0]), f"unknown key; allowed at the top level: {', '.join(sorted(TOP_KEYS))}")
    name = data.get("name")
    if not isinstance(name, str) or not NAME.match(name) or RESERVED.match(name):
        raise r.fail("name", f"{name!r} must be a lower-case identifier ([a-z][a-z0-9_]*, at most 40 characters)")
    r.model = name
    title = data.get("title", name)
    if not isinstance(title, str) or len(title) > 200 or not title.isprintable():
        raise r.fail("title", "must be a printable string of at most 200 characters")
    convention = data.get("convention", "standard")
    if convention not in ("standard", "modified"):
        raise r.fail("convention", f'{convention!r}; allowed: "standard" or "modified" (Craig/Khalil)')
    method = data.get("method", "newton_euler")
    if method not in ("newton_euler", "lagrange"):
        raise r.fail("method", f'{method!r}; allowed: "newton_euler" (default) or "lagrange" (up to 4 joints)')
    inertia_check = data.get("inertia_check", "physical")
    if inertia_check not in ("physical", "psd"):
        raise r.fail(
            "inertia_check",
            f'{inertia_check!r}; allowed: "physical" (default: positive semi-definite and '
            'the triangle inequalities) or "psd" (positive semi-definite only)',
        )
    gravity_raw = data.get("gravity", [0.0, 0.0, -9.81])
    if not isinstance(gravity_raw, list) or len(gravity_raw) != 3:
        raise r.fail("gravity", "must be a list of 3 numbers, m/s^2, in the base frame")
    gravity = [r.number(f"gravity[{k}]", v, "m/s^2") for k, v in enumerate(gravity_raw)]
    base = _transform(r, "base", data.get("base"))
    tool = _transform(r, "tool", data.get("tool"))
    joints = data.get("joint")
    if (
        not isinstance(joints, list)
        or not 1 <= len(joints) <= MAX_JOINTS
        or not all(isinstance(j, dict) for j in joints)
    ):
        raise r.fail("joint", f"needs 1 to {MAX_JOINTS} [[joint]] tables")
    if method == "lagrange" and len(joints) > 4:
        raise r.fail("method", '"lagrange" grows exponentially with the joints; it is allowed up to 4 joints')
    q = [sp.Symbol(f"q{i}", real=True) for i in range(1, len(joints) + 1)]
    rows, links, limits = [], [], []
    velocity: list[float] = []
    effort: list[float] = []
    for i, joint in enumerate(joints):
        key = f"joint[{i + 1}]"
        extra = set(joint) - JOINT_KEYS
        if extra:
            raise r.fail(f"{key}.{sorted(extra)[0]}", f"unknown key; allowed: {', '.join(sorted(JOINT_KEYS))}")
        kind = joint.get("type", "revolute")
        if kind not in ("revolute", "prismatic"):
            raise r.fail(f"{key}.type", f'{kind!r}; allowed: "revolute" or "prismatic"')
        a = r.number(f"{key}.a", joint.get("a", 0.0), "m")
        alpha = r.number(f"{key}.alpha", joint.get("alpha", 0.0), "rad", angle=True)
        d = r.number(f"{key}.d", joint.get("d", 0.0), "m")
        theta = r.number(f"{key}.theta", joint.get("theta", 0.0), "rad", angle=True)
        if kind == "revolute":
            theta = q[i] + theta
        else:
            d = q[i] + d
        rows.append(DHRow(a=a, alpha=alpha, d=d, theta=theta, joint=kind))
        mass = r.number(f"{key}.mass", joint.get("mass", 0.0), "kg", "nonnegative")
        com_raw = joint.get("com", [0.0, 0.0, 0.0])
        if not isinstance(com_raw, list) or len(com_raw) != 3:
            raise r.fail(f"{key}.com", "must be a list of 3 numbers, m, in the link's own D-H frame")
        com = [r.number(f"{key}.com[{k}]", v, "m") for k, v in enumerate(com_raw)]
        inertia_raw = joint.get("inertia", {})
        if not isinstance(inertia_raw, dict) or set(inertia_raw) - set(INERTIA_KEYS):
            raise r.fail(f"{key}.inertia", f"must be a table with keys among {', '.join(INERTIA_KEYS)} (kg m^2)")
        entries = {
            k: r.number(
                f"{key}.inertia.{k}", inertia_raw.get(k, 0.0), "kg m^2", "nonnegative" if k[0] == k[1] else "finite"
            )
            for k in INERTIA_KEYS
        }
        tensor = sp.ImmutableMatrix(
            [
                [entries["xx"], entries["xy"], entries["xz"]],
                [entries["xy"], entries["yy"], entries["yz"]],
                [entries["xz"], entries["yz"], entries["zz"]],
            ]
        )
        _check_inertia(r, key, tensor, triangle=inertia_check == "physical")
        links.append(LinkInertia(mass=mass, com=sp.ImmutableMatrix(com), inertia=tensor))
        limits.append(_limits(r, f"{key}.limits", joint.get("limits"), kind))
        rate, force = ("rad/s", "N m") if kind == "revolute" else ("m/s", "N")
        velocity.append(_positive_limit(r, f"{key}.velocity_limit", joint.get("velocity_limit"), rate))
        effort.append(_positive_limit(r, f"{key}.effort_limit", joint.get("effort_limit"), force))
    params = tuple(sym for sym, _, _, _ in r.symbols.values())
    return ArmModel(
        name=name,
        title=title,
        dh=tuple(rows),
        links=tuple(links),
        gravity=sp.ImmutableMatrix(gravity),
        params=params,
        defaults=tuple((n, v) for n, (_, v, _, _) in r.symbols.items()),
        param_docs=tuple((n, r.docs[n]) for n in r.symbols),
        param_bounds=tuple((n, b) for n, (_, _, _, b) in r.symbols.items()),
        joint_limits=tuple(limits),
        velocity_limits=tuple(velocity),
        effort_limits=tuple(effort),
        convention=convention,
        method=method,
        base=base,
        tool=tool,
    )


def _transform(r: _Reader, key: str, raw: Any) -> sp.ImmutableMatrix:
    """``base`` or ``tool``: ``{ xyz = [x, y, z], rpy = [roll, pitch, yaw] }`` (m; rad or ``{ deg = ... }``).

    As in URDF: ``R = Rz(yaw) Ry(pitch) Rx(roll)``, the translation applied first. Absent: the identity.
    """
    if raw is None:
        return sp.ImmutableMatrix(sp.eye(4))
    if not isinstance(raw, dict) or set(raw) - {"xyz", "rpy"}:
        raise r.fail(key, "must be a table { xyz = [x, y, z] (m), rpy = [roll, pitch, yaw] (rad) }")
    values = {}
    for part, unit in (("xyz", "m"), ("rpy", "rad")):
        v = raw.get(part, [0.0, 0.0, 0.0])
        if not isinstance(v, list) or len(v) != 3:
            raise r.fail(f"{key}.{part}", f"must be a list of 3 numbers ({unit})")
        values[part] = [r.number(f"{key}.{part}[{k}]", e, unit, angle=part == "rpy") for k, e in enumerate(v)]
    roll, pitch, yaw = values["rpy"]
    return sp.ImmutableMatrix(transform(rz(yaw) * ry(pitch) * rx(roll), sp.Matrix(values["xyz"])))


def _check_inertia(r: _Reader, key: str, tensor: sp.ImmutableMatrix, triangle: bool) -> None:
    """A numeric inertia tensor must be positive semi-definite and (``triangle``) satisfy the triangle inequalities."""
    problem = inertia_problem(tensor, triangle)
    if problem:
        hint = '; set inertia_check = "psd" at the top to accept such a model' if "triangle" in problem else ""
        raise r.fail(f"{key}.inertia", problem + hint)


def _positive_limit(r: _Reader, key: str, raw: Any, unit: str) -> float:
    """A joint's velocity or effort limit: a positive number in ``unit``; infinite (no limit) when absent."""
    if raw is None:
        return math.inf
    value = r._real(key, raw)
    if value <= 0:
        raise r.fail(key, f"{value} must be > 0 ({unit}); leave it out for no limit")
    return value


def _limits(r: _Reader, key: str, raw: Any, kind: str) -> tuple[float, float]:
    if raw is None:
        return (-math.inf, math.inf)
    if not isinstance(raw, list) or len(raw) != 2:
        raise r.fail(key, "must be [lower, upper] (rad, or { deg = ... }, for a revolute joint; m for a prismatic one)")
    values = []
    for k, v in enumerate(raw):
        if isinstance(v, dict) and set(v) == {"deg"} and kind == "revolute":
            values.append(math.radians(r._real(f"{key}[{k}]", v["deg"])))
        else:
            values.append(r._real(f"{key}[{k}]", v))
    if not values[0] < values[1]:
        raise r.fail(key, f"lower {values[0]} must be below upper {values[1]}")
    return (values[0], values[1])
