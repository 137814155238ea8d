"""The inertial-parameter regressor and the base parameters, for any arm: ``tau = Y(q, dq, ddq) pi``.

The joint torques are linear in each link's ten standard inertial parameters, taken about the origin of the
link's own D-H frame and in its axes (Khalil and Dombre, *Modeling, Identification and Control of Robots*,
ch. 9; the content of Pinocchio's dynamic parameters, in another order), and in the three parameters of its
joint's drive (rotor inertia reflected to the joint, viscous and Coulomb friction):

    pi_i = (XX_i, XY_i, XZ_i, YY_i, YZ_i, ZZ_i, MX_i, MY_i, MZ_i, M_i, Ia_i, Fv_i, Fc_i)

with ``J_i = [[XX, XY, XZ], [XY, YY, YZ], [XZ, YZ, ZZ]] = I_ci + M_i (|c_i|^2 E - c_i c_i^T)`` (kg m^2), the
first moments ``(MX, MY, MZ) = M_i c_i`` (kg m), the mass ``M_i`` (kg), and the drive's ``tau_i += Ia_i ddq_i +
Fv_i dq_i + Fc_i sign(dq_i)``; ``pi`` stacks link 1 first.

``regressor`` builds ``Y`` in the arm's Newton-Euler program, linear in ``pi`` by construction: the forward pass
is the one the inverse dynamics uses, and each column is the backward pass of the wrench that one unit
parameter of one link produces about that link's frame origin (``F = M dv + U MS``, ``N = J domega +
omega x J omega + MS x dv``). Its size is quadratic in the number of joints.

``base_parameters`` finds the base parameters: the columns of ``Y`` that are independent for all states and
how the others regroup into them, ``pi_base = K pi`` with ``Y = Y_base K``. The columns' linear relations hold
identically in the state, with coefficients that are functions of the D-H constants (for the 2-R,
``ZZ1R = ZZ1 + l1**2 M2``). They are found exactly: ``Y`` is evaluated in exact rational arithmetic at random
rational states (sines and cosines on rational points of the unit circle), keeping the arm's symbolic D-H
constants as symbols, and the reduced row echelon form of the stacked samples over that field gives ``K`` in
closed form. Earlier columns are preferred as pivots, so parameters of outer links regroup into inner ones as
in Khalil's rules.

That exact elimination is cheap while the angles of the geometry are exact (multiples of pi/2, degrees typed as
such) and its lengths decimals; an angle that is a float (1.5708, an rpy of a URDF, a measured offset) puts
decimals of sines and cosines into every product, and exact arithmetic on them crawled (an xArm7 with alpha =
1.5708 did not finish in 19.7 CPU-minutes). Such an arm's base parameters are found numerically instead, as
FIGAROH and Gautier's method do: ``Y`` is evaluated in floating point at random states, the columns are taken in
order and kept when they add to the numerical rank (Gram-Schmidt against the kept ones, so that earlier
columns stay the pivots, as in the exact method), and ``K`` is the least-squares solution of ``Y_base K = Y``,
rounded to 12 significant digits and checked to reproduce ``Y``. Its cost is that of a few hundred evaluations
of the program and one small least-squares problem, whatever the numbers.

An arm whose geometry holds a symbol needs ``K`` as a function of it. Where the symbols are lengths and the angles
exact, the exact elimination stays cheap and is kept. Where a symbol is an angle (``alpha = { symbol = "al" }``,
222 CPU-s for 2 joints by the elimination) the pivots are found numerically at random values of the symbols and
the coefficients exactly, link by link as Khalil's grouping rules regroup them (``_grouped_base_parameters``): each
column that is not a pivot is a combination of a few earlier columns of its own link and the one before
(``_relation``), whose coefficients, polynomials of low degree in the twists' sines and cosines and in the lengths,
solve a small system of exact samples; its ``K`` is that combination of theirs, composed in the polynomial ring.
The samples are polynomials in what stays unknown (a symbolic length, ``sin(al)``, ``cos(al)``), evaluated in
SymPy's sparse polynomial ring (``_evaluate_polys``: ``expand`` on expression trees had swelled past any budget once
a twist was shared by three joints), kept reduced by ``sin^2 = 1 - cos^2`` (``_Circle``) and built one state at a
time as the systems need rows (``_ExactSamples``); a float angle beside the symbols is the angle of a rational point
of the unit circle within 1e-30 of it (``_circle_point``), so that the samples stay rational. Each small system is
solved by interpolation (``_interpolated_solve``): solved in exact rationals at rational points, its degree in each
unknown found, its weights fitted on a tensor grid and checked off the grid (the samples evaluated one unknown at a
time, each partial result shared by every solve: ``_Values``); only where that fails with every earlier column does
a solve over rational functions of ``tan(al / 2)`` run (``_exact_solve``). Solved at once in terms of the pivots, a
column of a 6-joint arm with two twists and a shared length was one system of 31 unknowns of degree 6 in a twist at
351 points (its base parameters took 40 s, a 7-joint arm's 127 s); link by link the systems have at most 10 unknowns
of degree at most 2 (4.5 s and 7.5 s, the same ``K``).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, replace
from functools import cache
from typing import Any

import sympy as sp
from sympy.polys.matrices import DomainMatrix

from derive import newton_euler as ne
from derive.link_terms import cross, euler_moment
from derive.model import ArmModel, Placement
from derive.program import prune

INERTIAL = ("XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M")
# The drive of each joint: rotor inertia reflected to the joint (tau += Ia ddq), viscous (tau += Fv dq) and
# Coulomb (tau += Fc sign(dq)) friction, as SymPyBotics and Khalil's identification models have them.
DRIVE = ("Ia", "Fv", "Fc")
PARAMETERS = INERTIAL + DRIVE
PER_LINK = len(PARAMETERS)
_INERTIAL_UNITS = ("kg m^2",) * 6 + ("kg m",) * 3 + ("kg",)
_DRIVE_UNITS = {"revolute": ("kg m^2", "N m s", "N m"), "prismatic": ("kg", "N s/m", "N")}
# The symmetric basis matrix of each inertia parameter: J = sum_k pi_k E_k.
_INERTIA_BASIS = {
    "XX": ((0, 0),),
    "XY": ((0, 1), (1, 0)),
    "XZ": ((0, 2), (2, 0)),
    "YY": ((1, 1),),
    "YZ": ((1, 2), (2, 1)),
    "ZZ": ((2, 2),),
}
# Samples beyond the number needed to reach the rank: the chance that random rational states miss a relation of
# the columns is then nil, and a test checks the rank against floating-point samples.
_EXTRA_SAMPLES = 4


def parameter_names(arm: ArmModel) -> tuple[str, ...]:
    """``XX1, XY1, ..., M1, Ia1, Fv1, Fc1, XX2, ..., Fcn``: the order of ``pi`` and of the regressor's columns."""
    return tuple(f"{name}{i}" for i in range(1, arm.n + 1) for name in PARAMETERS)


def parameter_units(arm: ArmModel) -> tuple[str, ...]:
    """The SI unit of each parameter, in ``parameter_names`` order."""
    return tuple(u for row in arm.dh for u in (*_INERTIAL_UNITS, *_DRIVE_UNITS[row.joint]))


def standard_parameters(arm: ArmModel) -> tuple[sp.Expr, ...]:
    """``pi`` of ``arm`` from each link's mass, centre of mass and inertia about it, shape (13 n,).

    The models have no drives (rotor inertia, friction): their three parameters per joint are zero here, and
    identification estimates them.
    """
    out: list[sp.Expr] = []
    for link in arm.links:
        c = sp.Matrix(link.com)
        m = link.mass
        j = sp.Matrix(link.inertia) + m * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T)
        out += [j[0, 0], j[0, 1], j[0, 2], j[1, 1], j[1, 2], j[2, 2], m * c[0], m * c[1], m * c[2], m]
        out += [sp.S.Zero] * len(DRIVE)
    return tuple(sp.expand(e) for e in out)


def _unit_wrench(arm: ArmModel, motion: ne.LinkMotion, name: str) -> tuple[sp.Matrix, sp.Matrix]:
    """The force and the moment about the frame origin that one unit parameter of a link produces."""
    prog = ne.recursion(arm).program
    zero = sp.zeros(3, 1)
    if name == "M":
        return motion.dv, zero
    if name.startswith("M"):
        k = "XYZ".index(name[1])
        e = sp.Matrix([1 if i == k else 0 for i in range(3)])
        return prog.vector(motion.u[:, k]), prog.vector(cross(e, motion.dv))
    basis = sp.zeros(3, 3)
    for r, c in _INERTIA_BASIS[name]:
        basis[r, c] = 1
    w = motion.omega
    return zero, prog.vector(basis * motion.domega + cross(w, basis * w))


@cache
def regressor(arm: ArmModel) -> sp.Matrix:
    """``Y(q, dq, ddq)`` with ``tau = Y pi`` (gravity included), shape (n, 13 n), atoms of the arm's program."""
    n = arm.n
    prog = ne.recursion(arm).program
    motions = ne.link_motions(arm, list(arm.dq), list(arm.ddq), gravity=True)
    zero = sp.zeros(3, 1)
    columns = []
    for j, motion in enumerate(motions):
        for name in INERTIAL:
            force, moment = _unit_wrench(arm, motion, name)
            forces = [force if i == j else zero for i in range(n)]
            moments = [moment if i == j else zero for i in range(n)]
            columns.append(ne.transmit(arm, forces, moments, [zero] * n))
        drive = (arm.ddq[j], arm.dq[j], prog.let(sp.sign(arm.dq[j])))
        for value in drive:  # the joint's own torque only
            columns.append([value if i == j else sp.S.Zero for i in range(n)])
    return sp.Matrix(n, PER_LINK * n, lambda i, k: columns[k][i])


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of an arm: ``pi_base = grouping * pi`` and ``Y_base = Y[:, columns]``."""

    columns: tuple[int, ...]  # the independent columns of Y (0-based), in order
    names: tuple[str, ...]  # each base parameter: its pivot's name, with "R" when others regroup into it
    grouping: sp.Matrix  # shape (r, 13 n), entries functions of the D-H constants


def _rational(e: sp.Expr) -> sp.Expr:
    """``e`` with every float replaced by the exact decimal it was written as (0.4318 -> 2159/5000)."""
    floats = e.atoms(sp.Float)
    return e.xreplace({f: sp.Rational(str(f)) for f in floats}) if floats else e


def _decimal(e: sp.Expr) -> sp.Expr:
    """``e`` with every non-integer rational as a 17-digit float (the double the generated code reads)."""
    fractions = [r for r in e.atoms(sp.Rational) if not r.is_Integer]
    return e.xreplace({r: sp.Float(r, 17) for r in fractions}) if fractions else e


def _unit_circle_point(rng: random.Random) -> tuple[sp.Rational, sp.Rational]:
    """A random rational point (cos, sin) of the unit circle."""
    t = sp.Rational(rng.randint(-40, 40), rng.randint(1, 40))
    return (1 - t**2) / (1 + t**2), 2 * t / (1 + t**2)


def _sample_values(arm: ArmModel, rng: random.Random) -> tuple[dict[sp.Expr, sp.Expr], dict[sp.Symbol, sp.Expr]]:
    """Exact values at one random state: the revolute joints' and the other joint symbols'.

    For a revolute joint ``{q_i: phi_i - offset_i, sin(phi_i): s, cos(phi_i): c}`` (the angle substitution first,
    then the trigonometric values); a rational value for every other joint symbol. The whole angle ``theta_i = q_i +
    offset_i`` is sampled, so that its sine and cosine are a rational point of the unit circle whatever the offset
    (``sin(q + pi/18)`` would hold ``cos(pi/18)``, and the exact elimination would crawl through algebraic numbers),
    and a composite angle ``theta_2 + theta_3`` expands into them.
    """
    trig: dict[sp.Expr, sp.Expr] = {}
    symbols: dict[sp.Symbol, sp.Expr] = {}
    for i, (row, q, dq, ddq) in enumerate(zip(arm.dh, arm.q, arm.dq, arm.ddq)):
        if row.joint == "revolute":
            phi = sp.Dummy(f"phi{i + 1}")  # never one of the arm's own symbols
            c, s = _unit_circle_point(rng)
            trig[q] = phi - (row.theta - q)
            trig[sp.sin(phi)], trig[sp.cos(phi)] = s, c
        else:
            symbols[q] = sp.Rational(rng.randint(-20, 20), rng.randint(1, 20))
        symbols[dq] = sp.Rational(rng.randint(-20, 20), rng.randint(1, 20))
        symbols[ddq] = sp.Rational(rng.randint(-20, 20), rng.randint(1, 20))
    return trig, symbols


def _evaluate(
    assignments: list[tuple[sp.Symbol, sp.Expr]],
    outputs: list[sp.Expr],
    trig: dict[sp.Expr, sp.Expr],
    symbols: dict[sp.Symbol, sp.Expr],
) -> list[sp.Expr]:
    """The outputs of a program at exact values; the remaining symbols (D-H constants, gravity) stay symbols."""
    _, polys = _evaluate_polys(assignments, outputs, trig, symbols)
    return [p.as_expr() for p in polys]


def _evaluate_polys(
    assignments: list[tuple[sp.Symbol, sp.Expr]],
    outputs: list[sp.Expr],
    trig: dict[sp.Expr, sp.Expr],
    symbols: dict[sp.Symbol, sp.Expr],
    ring: Any = None,
) -> tuple[Any, list[Any]]:
    """``_evaluate``'s outputs as elements of a polynomial ring over the rationals (``ring``, or a new one).

    Each value is a polynomial over the rationals in what remains (a symbolic length, ``sin(al)``, ``cos(al)``),
    held in SymPy's sparse polynomial ring: adding and multiplying polynomials there is what ``expand`` did on
    expression trees, at a small fraction of the cost (a twist shared by three joints: minutes to a second).
    """
    angles = {q: v for q, v in trig.items() if q.is_Symbol}
    functions = {f: v for f, v in trig.items() if not f.is_Symbol}
    assigned = {lhs for lhs, _ in assignments}

    def expanded(f: sp.Expr) -> sp.Expr:
        # sin(phi_2 + phi_3) = sin phi_2 cos phi_3 + cos phi_2 sin phi_3, then the sampled values
        return _rational(sp.expand_trig(f.xreplace(angles)).xreplace(functions))

    given = {x for x, v in symbols.items() if sp.sympify(v).is_Number}

    def free(e: sp.Expr) -> set[sp.Expr]:
        """The atoms of ``e`` that stay unknown: symbols not given, and sines and cosines of them."""
        out: set[sp.Expr] = set()
        for x in e.free_symbols & (set(symbols) - given):
            out |= free(sp.sympify(symbols[x]))
        for f in e.atoms(sp.sin, sp.cos):
            if f in symbols:  # a sine of a number, given (a point of the unit circle)
                out |= free(sp.sympify(symbols[f]))
            elif f.free_symbols & set(angles):
                out |= free(expanded(f))
            elif not f.free_symbols & (assigned | set(symbols)):
                out.add(f)
        for x in e.free_symbols - assigned - set(symbols) - set(angles) - out:
            if not any(x in f.free_symbols for f in out):
                out.add(x)
        return out

    if ring is None:
        unknown: set[sp.Expr] = set()
        for _, rhs in assignments:
            unknown |= free(rhs)
        for e in outputs:
            unknown |= free(sp.sympify(e))
        atoms = sorted(unknown, key=sp.default_sort_key)
        ring = sp.ring(atoms or [sp.Dummy("unused")], sp.QQ)[0]
    generator = dict(zip(ring.symbols, ring.gens))
    values: dict[sp.Basic, Any] = {}
    trig_values: dict[sp.Expr, Any] = {}
    circle = _Circle(ring)

    def convert(e: sp.Expr) -> Any:
        if e in generator:
            return generator[e]
        if e.is_Symbol:
            if e not in values:
                values[e] = convert(sp.sympify(symbols[e]))
            return values[e]
        if e.is_Number:
            r = sp.Rational(str(e)) if isinstance(e, sp.Float) else sp.Rational(e)
            return ring(sp.QQ(int(r.p), int(r.q)))
        if isinstance(e, (sp.sin, sp.cos)):
            if e in symbols:
                return convert(sp.sympify(symbols[e]))
            if e not in trig_values:
                trig_values[e] = convert(expanded(e))
            return trig_values[e]
        if isinstance(e, sp.Add):
            total = ring.zero
            for a in e.args:
                total += convert(a)
            return total
        if isinstance(e, sp.Mul):
            product = ring.one
            for a in e.args:
                product = circle.reduced(product * convert(a))
            return product
        if isinstance(e, sp.Pow) and e.exp.is_Integer:
            base = convert(e.base)
            if e.exp >= 0:
                return circle.reduced(base ** int(e.exp))
            if base.is_ground:
                return ring(1 / base.LC) ** int(-e.exp)
        if isinstance(e, sp.Function):  # sign(dq) of friction: a function of known numbers is a number
            args = [convert(a) for a in e.args]
            if all(a.is_ground for a in args):
                value = e.func(*(sp.Rational(int(a.LC.numerator), int(a.LC.denominator)) for a in args))
                if value.is_Rational:
                    return ring(sp.QQ(int(value.p), int(value.q)))
        raise AssertionError(f"the exact evaluation meets {e}, which is not a polynomial in its unknowns")

    for lhs, rhs in assignments:
        values[lhs] = convert(rhs)
    return ring, [convert(sp.sympify(e)) for e in outputs]


class _Circle:
    """Polynomials of a ring reduced by ``sin^2 x = 1 - cos^2 x`` for each angle ``x`` whose sine and cosine it has.

    Reduced, a polynomial is linear in each sine (``A(cos x) + sin x B(cos x)``): the same function of the angle with
    far fewer terms (a 7-joint arm with a twist shared by six joints: a degree-12 polynomial in two generators has up
    to 91 terms, reduced at most 25), which is what the exact samples cost to build and to evaluate.
    """

    def __init__(self, ring: Any) -> None:
        self.ring = ring
        atoms = list(ring.symbols)
        self.pairs = [
            (k, atoms.index(sp.cos(g.args[0])))
            for k, g in enumerate(atoms)
            if isinstance(g, sp.sin) and sp.cos(g.args[0]) in atoms
        ]

    def reduced(self, p: Any) -> Any:
        if not self.pairs or not any(m[s] > 1 for m in p for s, _ in self.pairs):
            return p
        terms = dict(p.items())
        for s, c in self.pairs:
            if not any(m[s] > 1 for m in terms):
                continue
            out: dict[tuple[int, ...], Any] = {}
            for m, coefficient in terms.items():
                half, odd = divmod(m[s], 2)
                for i in range(half + 1):  # sin^(2h) = (1 - cos^2)^h = sum_i C(h, i) (-cos^2)^i
                    n = list(m)
                    n[s], n[c] = odd, m[c] + 2 * i
                    key = tuple(n)
                    value = coefficient * (-1) ** i * math.comb(half, i)
                    out[key] = out[key] + value if key in out else value
            terms = {m: v for m, v in out.items() if v}
        return self.ring.from_dict(terms) if terms else self.ring.zero


def _exact(arm: ArmModel) -> ArmModel:
    """``arm`` with every float of its D-H table and gravity written as the exact decimal it was typed as.

    The regressor of the arm itself folds products of floats while it is built (``0.4318**2`` rounded), which
    breaks the columns' exact relations by an ulp; the exact arm keeps them exact.
    """
    rows = tuple(
        replace(
            r,
            rotation=r.rotation.applyfunc(_rational),
            translation=r.translation.applyfunc(_rational),
            d=_rational(r.d),
            theta=_rational(r.theta),
        )
        if isinstance(r, Placement)
        else replace(r, a=_rational(r.a), alpha=_rational(r.alpha), d=_rational(r.d), theta=_rational(r.theta))
        for r in arm.dh
    )
    return replace(
        arm,
        dh=rows,
        gravity=sp.ImmutableMatrix(arm.gravity.applyfunc(_rational)),
        tool=sp.ImmutableMatrix(arm.tool.applyfunc(_rational)),
        base=sp.ImmutableMatrix(arm.base.applyfunc(_rational)),
    )


def exact_geometry(arm: ArmModel) -> bool:
    """Whether the exact elimination is cheap for ``arm``: no float in an angle or a rotation of its geometry.

    A symbol in the geometry also keeps the exact method (the numerical one could not give ``K`` as its function).
    """
    angles: list[sp.Expr] = [*arm.base[:3, :3]]  # the base rotation turns gravity, so the regressor's numbers
    symbols: set[sp.Basic] = set(arm.gravity.free_symbols) | set(arm.tool.free_symbols) | set(arm.base.free_symbols)
    for row, q in zip(arm.dh, arm.q):
        offset = row.theta - q if row.joint == "revolute" else row.theta
        if isinstance(row, Placement):
            angles += [*row.rotation, offset]
            entries: list[sp.Expr] = [*row.rotation, *row.translation, row.d, row.theta]
        else:
            angles += [row.alpha, offset]
            entries = [row.a, row.alpha, row.d, row.theta]
        symbols |= set().union(*(sp.sympify(e).free_symbols for e in entries)) - {q}
    if symbols:
        return True
    return not any(sp.sympify(e).atoms(sp.Float) for e in angles)


def _symbolic_angles(arm: ArmModel) -> bool:
    """Whether a symbol appears in an angle of the geometry, or a float angle beside a symbol elsewhere in it."""
    floats = False
    for row, q in zip(arm.dh, arm.q):
        offset = row.theta - q if row.joint == "revolute" else row.theta
        angles = [*row.rotation, offset] if isinstance(row, Placement) else [row.alpha, offset]
        for e in angles:
            e = sp.sympify(e)
            if e.free_symbols:
                return True
            floats |= bool(e.atoms(sp.Float))
    return floats


@cache
def base_parameters(arm: ArmModel) -> BaseParameters:
    """The base parameters of ``arm``: in closed form, or numerically for float angles (the module docstring)."""
    if not exact_geometry(arm):
        return _numerical_base_parameters(arm)
    if _symbolic_angles(arm):
        return _grouped_base_parameters(arm)
    arm = _exact(arm)
    y = regressor(arm)
    n, p = y.shape
    outputs = list(y)
    assignments = prune(ne.recursion(arm).program.assignments, outputs)
    rng = random.Random(20261215)  # fixed: the generated text must not change between runs
    rows: list[list[sp.Expr]] = []
    for _ in range(math.ceil(p / n) + _EXTRA_SAMPLES):
        trig, symbols = _sample_values(arm, rng)
        values = _evaluate(assignments, outputs, trig, symbols)
        angles = {s for f in trig if isinstance(f, sp.sin) for s in f.free_symbols}
        joint_symbols = set(arm.q) | set(arm.dq) | set(arm.ddq) | angles
        left = set().union(*(sp.sympify(v).free_symbols for v in values)) & joint_symbols
        if left:
            raise AssertionError(f"{arm.name}: the regressor still depends on {sorted(map(str, left))} at a sample")
        rows += [values[i * p : (i + 1) * p] for i in range(n)]
    reduced, pivots = DomainMatrix.from_Matrix(sp.Matrix(rows)).to_field().rref()
    # Exact decimals back to floats (17 digits, so the generated code reads the same double).
    grouping = reduced.to_Matrix()[: len(pivots), :].applyfunc(lambda e: _decimal(sp.factor(e)))
    names = []
    base = parameter_names(arm)
    for r, c in enumerate(pivots):
        regrouped = any(grouping[r, k] != 0 for k in range(p) if k != c)
        names.append(base[c] + ("R" if regrouped else ""))
    return BaseParameters(tuple(int(c) for c in pivots), tuple(names), grouping)


# The numerical method: a column is independent when Gram-Schmidt leaves more than this fraction of its norm; a
# column whose norm is below _ZERO of the largest is zero (its parameter never moves a joint).
_RANK_TOLERANCE = 1e-8
_ZERO = 1e-10
_SIGNIFICANT = 12


def _numeric(e: sp.Basic, values: dict[sp.Basic, Any]) -> Any:
    """``e`` evaluated with NumPy on arrays of samples (one walk of the tree, whatever their number)."""
    import numpy as np

    if e.is_Symbol:
        return values[e]
    if e.is_number:
        return float(e)  # type: ignore[arg-type]
    args = [_numeric(a, values) for a in e.args]
    if e.is_Add:
        return sum(args[1:], args[0])
    if e.is_Mul:
        out = args[0]
        for a in args[1:]:
            out = out * a
        return out
    if e.is_Pow:
        return args[0] ** args[1]
    functions = {sp.sin: np.sin, sp.cos: np.cos, sp.sign: np.sign}
    if e.func in functions:
        return functions[e.func](args[0])
    raise AssertionError(f"the regressor program holds {e.func.__name__}, which the numerical evaluation lacks")


def _numeric_samples(arm: ArmModel, constants: dict[sp.Basic, float]) -> Any:
    """``Y`` in floating point at random states, rows stacked, shape (samples * n, p).

    ``constants`` gives a value to every symbol of the geometry (none when it has none).
    """
    import numpy as np

    y = regressor(arm)
    n, p = y.shape
    outputs = list(y)
    assignments = prune(ne.recursion(arm).program.assignments, outputs)
    samples = 2 * (math.ceil(p / n) + _EXTRA_SAMPLES)
    rng = np.random.default_rng(20261222)  # fixed: the generated text must not change between runs
    values: dict[sp.Basic, Any] = dict(constants)
    for q, dq, ddq in zip(arm.q, arm.dq, arm.ddq):
        values[q] = rng.uniform(-np.pi, np.pi, samples)
        values[dq] = rng.normal(0.0, 2.0, samples)
        values[ddq] = rng.normal(0.0, 5.0, samples)
    for lhs, rhs in assignments:
        values[lhs] = _numeric(rhs, values)
    w = np.stack([np.broadcast_to(np.asarray(_numeric(sp.sympify(e), values), float), samples) for e in outputs])
    return w.reshape(n, p, samples).transpose(2, 0, 1).reshape(samples * n, p)


def _numerical_pivots(w: Any) -> tuple[list[int], Any]:
    """The columns of ``w`` that add to its numerical rank, in order, and ``K`` with ``w = w[:, columns] K``."""
    import numpy as np

    p = w.shape[1]
    norms = np.linalg.norm(w, axis=0)
    largest = float(norms.max())
    basis = np.zeros((w.shape[0], 0))
    columns: list[int] = []
    for k in range(p):
        if norms[k] <= _ZERO * largest:
            continue
        v = w[:, k].copy()
        for _ in range(2):  # twice is enough (Kahan): the residual is then orthogonal to the basis
            v -= basis @ (basis.T @ v)
        if np.linalg.norm(v) > _RANK_TOLERANCE * norms[k]:
            columns.append(k)
            basis = np.column_stack([basis, v / np.linalg.norm(v)])
    k_matrix = np.linalg.lstsq(w[:, columns], w, rcond=None)[0]
    k_matrix[np.abs(k_matrix) < _ZERO] = 0.0
    for r, c in enumerate(columns):
        k_matrix[:, c] = 0.0
        k_matrix[r, c] = 1.0
    return columns, k_matrix


def _named(arm: ArmModel, columns: list[int], grouping: sp.Matrix) -> BaseParameters:
    base = parameter_names(arm)
    names = []
    for r, c in enumerate(columns):
        regrouped = any(grouping[r, k] != 0 for k in range(grouping.cols) if k != c)
        names.append(base[c] + ("R" if regrouped else ""))
    return BaseParameters(tuple(columns), tuple(names), grouping)


def _numerical_base_parameters(arm: ArmModel) -> BaseParameters:
    """The base parameters from floating-point samples of ``Y`` (see the module docstring)."""
    import numpy as np

    w = _numeric_samples(arm, {})
    p = w.shape[1]
    columns, k_matrix = _numerical_pivots(w)
    k_matrix = np.array([[float(f"{v:.{_SIGNIFICANT}g}") for v in row] for row in k_matrix])
    residual = np.linalg.norm(w - w[:, columns] @ k_matrix) / max(float(np.linalg.norm(w)), 1e-300)
    if not residual <= 1e-9:
        raise AssertionError(f"{arm.name}: the numerical base parameters reproduce Y only to {residual:.2e}")
    grouping = sp.Matrix(len(columns), p, lambda r, c: _grouping_entry(float(k_matrix[r, c])))
    return _named(arm, columns, grouping)


def _geometry_symbols(arm: ArmModel) -> list[sp.Symbol]:
    """The parameters the regressor depends on (lengths, angles, gravity), in ``params`` order."""
    outputs = list(regressor(arm))
    used = set().union(*(sp.sympify(e).free_symbols for e in outputs))
    for _, rhs in prune(ne.recursion(arm).program.assignments, outputs):
        used |= rhs.free_symbols
    return [s for s in arm.params if s in used]


def _generic_values(arm: ArmModel, symbols: list[sp.Symbol]) -> dict[sp.Basic, float]:
    """Random values of the geometry's symbols near their defaults (never a special value such as 90 degrees)."""
    import numpy as np

    rng = np.random.default_rng(20261223)
    defaults = dict(arm.defaults)
    out: dict[sp.Basic, float] = {}
    for s in symbols:
        d = defaults[str(s)]
        out[s] = float(d * rng.uniform(0.7, 1.3) + rng.uniform(0.05, 0.3) * rng.choice([-1.0, 1.0]))
    return out


def _circle_point(x: sp.Expr) -> tuple[sp.Rational, sp.Rational]:
    """``(sin x', cos x')``, rational: ``x' = 2 atan(t)`` for a rational ``t`` within 1e-30 of ``tan(x/2)``.

    ``t`` is the best rational approximation of ``tan(x/2)`` (40 digits) whose denominator is at most 1e18, so
    ``x'`` is within about 1e-36 of ``x``, and its sine ``2t/(1 + t^2)`` and cosine ``(1 - t^2)/(1 + t^2)`` are
    rationals of some 40 digits that lie exactly on the unit circle.
    """
    from fractions import Fraction

    half = sp.tan(x / 2).evalf(40)
    if not half.is_finite:  # x = pi: the point (0, -1)
        return sp.Integer(0), sp.Integer(-1)
    f = Fraction(str(half)).limit_denominator(10**18)
    t = sp.Rational(f.numerator, f.denominator)
    return 2 * t / (1 + t**2), (1 - t**2) / (1 + t**2)


def _grouped_base_parameters(arm: ArmModel, window: int | None = 1) -> BaseParameters:
    """A symbol in an angle (or a float angle beside a symbol): numerical pivots, exact coefficients.

    Exact row reduction over rational functions of a symbolic angle crawled (a 2-joint arm with a symbolic twist
    took 222 CPU-s, and with the symbol shared by two joints did not finish in 30 minutes). Instead the pivots are
    the numerical method's, at random values of the symbols, and the coefficients are found exactly link by link,
    as Khalil's grouping rules regroup them: each column that is not a pivot is, identically in the state, a
    combination of a few earlier columns of its own link and of the ``window`` links before it (``_relation``).
    Those few coefficients, polynomials of low degree in the twist's sine and cosine and in the lengths, are the
    solution of a small system of exact samples of ``Y`` (the rows chosen where it is best conditioned numerically),
    and the column's grouping ``K`` is that combination of the groupings of the columns it names, composed in the
    polynomial ring. Where the columns of the window do not hold the column, or hold it only with a rational
    function (a column of the window that carries one of an earlier link divided by a sine), the window widens by
    a link, up to every earlier column (``window=None`` starts there): the column's ``K`` in terms of the pivots at
    once, one system of up to 31 unknowns whose coefficients reach degree 6 in a twist (for every column so, the
    base parameters of a 6-joint arm took 40 s and of a 7-joint one 127 s; link by link 4.5 s and 7.5 s). Every
    coefficient is checked against the numerical one.
    """
    import numpy as np

    symbols = _geometry_symbols(arm)
    constants = _generic_values(arm, symbols)
    w = _numeric_samples(arm, constants)
    p = w.shape[1]
    columns, k_numeric = _numerical_pivots(w)
    samples = _ExactSamples(arm, constants)
    ring = samples.ring
    circle = _Circle(ring)
    evaluated = _Values()
    norms = np.linalg.norm(w, axis=0)
    nonzero = [k for k in range(p) if norms[k] > _ZERO * float(norms.max())]
    # each column's grouping: pivot row -> a polynomial of the ring (an expression where the field method found a
    # rational function, every earlier column at once)
    grouping_of: dict[int, dict[int, Any]] = {c: {r: ring.one} for r, c in enumerate(columns)}
    for c in nonzero:
        if c in columns or not k_numeric[:, c].any():
            continue
        first = 0 if window is None else max(c // PER_LINK - window, 0)
        while True:
            support = _relation(w, nonzero, c, first * PER_LINK)
            x = None
            if support is not None:
                chosen = samples.rows_for(support, c)
                a = [[samples.rows[i][b] for b in support] for i in chosen]
                rhs = [samples.rows[i][c] for i in chosen]
                x = _interpolated_solve(ring, a, rhs, evaluated) if first else _exact_solve(ring, a, rhs, evaluated)
            if x is not None:
                break
            if first == 0:
                raise AssertionError(f"{arm.name}: column {c} is no combination of the earlier ones exactly")
            first -= 1
        assert support is not None  # x is a solution for it
        total: dict[int, Any] = {}
        for b, value in zip(support, x):
            coefficient = _polynomial(ring, value)
            for r, k in grouping_of[b].items():
                if isinstance(coefficient, sp.Expr) or isinstance(k, sp.Expr) or isinstance(total.get(r), sp.Expr):
                    sum_ = total[r].as_expr() if r in total else sp.Integer(0)
                    total[r] = sp.cancel(sum_ + coefficient.as_expr() * k.as_expr())
                else:
                    term = circle.reduced(coefficient * k)
                    total[r] = total[r] + term if r in total else term
        grouping_of[c] = {r: k for r, k in total.items() if k}
    at = samples.at
    grouping = sp.zeros(len(columns), p)
    for c, entries in grouping_of.items():
        for r in range(len(columns)):
            coefficient = _decimal(entries[r].as_expr()) if r in entries else sp.Integer(0)
            check = float(coefficient.xreplace(at).evalf(17))
            if not abs(check - k_numeric[r, c]) <= 1e-7 * max(1.0, abs(k_numeric[r, c])):
                raise AssertionError(
                    f"{arm.name}: the exact regrouping of column {c} into {columns[r]} ({check}) is not the "
                    f"numerical one ({k_numeric[r, c]})"
                )
            grouping[r, c] = coefficient
    return _named(arm, columns, grouping)


def _polynomial(ring: Any, e: sp.Expr) -> Any:
    """``e`` as a polynomial of ``ring``, or ``e`` itself where it is a rational function."""
    try:
        return ring(e)
    except ValueError:
        return e


def _relation(w: Any, nonzero: list[int], c: int, start: int) -> list[int] | None:
    """The columns from ``start`` on and before ``c`` whose combination column ``c`` of ``w`` is, or ``None``.

    The nonzero ones are taken in order and kept while they add to the numerical rank (Gram-Schmidt, as
    ``_numerical_pivots``), so that the combination is unique; ``None`` when the kept ones do not hold ``c``. Of the
    combination only the columns with a coefficient are returned.
    """
    import numpy as np

    norms = np.linalg.norm(w, axis=0)
    kept: list[int] = []
    basis = np.zeros((w.shape[0], 0))
    for b in [b for b in nonzero if start <= b < c] + [c]:
        v = w[:, b].copy()
        for _ in range(2):  # twice is enough (Kahan): the residual is then orthogonal to the basis
            v -= basis @ (basis.T @ v)
        independent = np.linalg.norm(v) > _RANK_TOLERANCE * norms[b]
        if b == c:
            if independent:
                return None
            break
        if independent:
            kept.append(b)
            basis = np.column_stack([basis, v / np.linalg.norm(v)])
    coefficients = np.linalg.lstsq(w[:, kept], w[:, c], rcond=None)[0]
    return [b for b, x in zip(kept, coefficients) if abs(x) > _ZERO]


class _ExactSamples:
    """Exact samples of ``Y`` at random rational states, polynomials in what stays unknown, built as they are needed.

    Each sample is the regressor's program evaluated in the polynomial ring (``_evaluate_polys``), the bulk of the
    cost, so a state is added only when the rows so far do not determine a relation.
    """

    def __init__(self, arm: ArmModel, constants: dict[sp.Basic, float]) -> None:
        import numpy as np

        exact = _exact(arm)
        self.arm, self.exact = arm, exact
        y = regressor(exact)
        self.outputs = list(y)
        self.n, self.p = y.shape
        self.assignments = prune(ne.recursion(exact).program.assignments, self.outputs)
        # The sines and cosines of numbers (a float twist, 1.5708, written exactly as 19635/12500) are irrational:
        # exact arithmetic on them crawled, and as symbols of their own they were two more unknowns for the
        # interpolation. Each such angle x is instead the angle of a rational point of the unit circle within 1e-30
        # of it (``_circle_point``): the samples stay rational and keep sin^2 + cos^2 = 1 exactly, and a grouping
        # coefficient, a polynomial in that point, is the coefficient at x to far below a double's rounding.
        numbers = {f for _, rhs in self.assignments for f in rhs.atoms(sp.sin, sp.cos) if not f.free_symbols}
        self.on_circle: dict[sp.Expr, sp.Expr] = {}
        for x in sorted({f.args[0] for f in numbers}, key=sp.default_sort_key):
            self.on_circle[sp.sin(x)], self.on_circle[sp.cos(x)] = _circle_point(x)
        self.at = {s: sp.Float(v, 17) for s, v in constants.items()}
        self.rng = random.Random(20261215)  # fixed: the generated text must not change between runs
        self.rows: list[list[Any]] = []
        self.numeric = np.zeros((0, self.p))
        self.powers: dict[tuple[int, int], float] = {}
        self.ring: Any = None
        self._add()

    def _add(self) -> None:
        import numpy as np

        trig, state = _sample_values(self.exact, self.rng)
        values: dict[sp.Symbol, Any] = {**state, **self.on_circle}  # type: ignore[dict-item]
        self.ring, polys = _evaluate_polys(self.assignments, self.outputs, trig, values, self.ring)
        if not self.rows:
            self.point = [float(sp.sympify(g).xreplace(self.at).evalf(17)) for g in self.ring.symbols]
        new = [polys[i * self.p : (i + 1) * self.p] for i in range(self.n)]
        self.rows += new
        self.numeric = np.vstack([self.numeric, [[_at(e, self.point, self.powers) for e in row] for row in new]])

    def rows_for(self, support: list[int], c: int) -> list[int]:
        """``len(support)`` rows on which the columns ``support`` are independent, best-conditioned first."""
        import numpy as np

        k = len(support)
        while True:
            block = self.numeric[:, support]
            chosen: list[int] = []
            basis = np.zeros((0, k))
            for i in np.argsort(-np.linalg.norm(block, axis=1), kind="stable"):  # greedy: Gram-Schmidt of the rows
                v = block[i] - basis.T @ (basis @ block[i]) if len(basis) else block[i].copy()
                if np.linalg.norm(v) > 1e-6 * max(float(np.linalg.norm(block[i])), 1e-300):
                    chosen.append(int(i))
                    basis = np.vstack([basis, v / np.linalg.norm(v)])
                if len(chosen) == k:
                    return chosen
            if len(self.rows) >= (math.ceil(self.p / self.n) + _EXTRA_SAMPLES) * self.n:
                raise AssertionError(f"{self.arm.name}: no exact rows determine the regrouping of column {c}")
            self._add()


def _exact_solve(ring: Any, a: list[list[Any]], b: list[Any], values: _Values | None = None) -> list[sp.Expr]:
    """The solution of the small exact system ``a x = b`` whose entries are polynomials of ``ring``.

    Where the only unknowns are one symbolic angle's sine and cosine (a twist shared by any number of joints), by
    interpolation (``_interpolated_solve``); otherwise in the field of rational functions of the unknowns (SymPy's
    ``DomainMatrix``), a symbolic angle's sine and cosine written through ``t = tan(angle / 2)``
    (``sin = 2t/(1 + t^2)``, ``cos = (1 - t^2)/(1 + t^2)``) so that the field has no relation ``sin^2 + cos^2 = 1``
    to miss, and the solution written back in the sine and cosine (``_from_half_angle``). An LU solve on
    expression trees built fractions of fractions that ``cancel`` crawled on.
    """
    from sympy.polys.matrices import DomainMatrix

    solved = _interpolated_solve(ring, a, b, values or _Values())
    if solved is not None:
        return solved
    entries = [p.as_expr() for row in a for p in row] + [p.as_expr() for p in b]
    trig = set().union(*(e.atoms(sp.sin, sp.cos) for e in entries))
    angles = sorted({f.args[0] for f in trig}, key=sp.default_sort_key)
    if not all(x.is_Symbol for x in angles):
        raise AssertionError(f"the exact regrouping meets angles {angles} that are not symbols")
    half = {x: sp.Dummy(f"t_{x}") for x in angles}
    weierstrass = {}
    for x, t in half.items():
        weierstrass[sp.sin(x)] = 2 * t / (1 + t**2)
        weierstrass[sp.cos(x)] = (1 - t**2) / (1 + t**2)
    symbols = set().union(*(e.free_symbols for e in entries)) - set(angles)
    gens = sorted(symbols, key=sp.default_sort_key) + list(half.values())
    field = sp.QQ.frac_field(*gens) if gens else sp.QQ
    k = len(b)
    cells = [field.from_sympy(e.xreplace(weierstrass)) for e in entries]
    matrix = DomainMatrix([cells[r * k : (r + 1) * k] for r in range(k)], (k, k), field)
    rhs = DomainMatrix([[cell] for cell in cells[k * k :]], (k, 1), field)
    return [_from_half_angle(sp.cancel(x), half) for x in matrix.lu_solve(rhs).to_Matrix()]


def _at(p: Any, point: list[float], powers: dict[tuple[int, int], float] | None = None) -> float:
    """The polynomial ``p`` (of a ``sp.ring``) at ``point`` in floating point, one value per generator.

    A plain sum of terms, without SymPy's domain conversions or its sorting of the terms; ``powers`` caches the powers
    of the point's values between calls at the same point.
    """
    cache: dict[tuple[int, int], float] = {} if powers is None else powers
    total = 0.0
    for monomial, coefficient in p.items():
        term = float(coefficient)
        for g, e in enumerate(monomial):
            if e:
                key = (g, e)
                if key not in cache:
                    cache[key] = point[g] ** e
                term *= cache[key]
        total += term
    return total


class _Values:
    """The sample polynomials with some unknowns set to the interpolation's values, shared by every column's solve.

    An interpolation visits points that share most of their values (a line holds every unknown but one; the tensor
    grid varies the last unknown fastest), so a polynomial is evaluated one unknown at a time, each partial result
    kept: the unknowns held are substituted once, and each further step costs the few terms left in the last unknown
    instead of the polynomial's every term. The columns' small systems are made of the same sample polynomials at
    the same points, so what one column's solve found serves the others.
    """

    def __init__(self) -> None:
        self.partials: dict[tuple[int, int], Any] = {}
        # a prefix of set generators is a node of a tree, numbered once: the root 0 (nothing set), and each node
        # (its parent, the generators it sets, their values), so that a lookup hashes two small integers, not points
        self.nodes: dict[tuple[int, tuple[int, ...], tuple[Any, ...]], int] = {}
        self.parents: list[tuple[int, tuple[int, ...], tuple[Any, ...]]] = [(0, (), ())]
        self.powers: list[dict[tuple[int, int], Any]] = [{}]

    def node(self, parent: int, gens: tuple[int, ...], point: tuple[Any, ...]) -> int:
        """The prefix ``parent`` with ``gens`` set to ``point``."""
        key = (parent, gens, point)
        found = self.nodes.get(key)
        if found is None:
            found = self.nodes[key] = len(self.parents)
            self.parents.append(key)
            self.powers.append({})
        return found

    def _term(self, node: int, monomial: tuple[int, ...], coefficient: Any) -> Any:
        """The term's coefficient times the values ``node`` sets its generators to, raised to their exponents."""
        _, gens, point = self.parents[node]
        powers = self.powers[node]
        for q, g in enumerate(gens):
            e = monomial[g]
            if e:
                factor = powers.get((q, e))
                if factor is None:
                    factor = powers[(q, e)] = point[q] ** e
                coefficient = coefficient * factor
        return coefficient

    def at(self, p: Any, node: int) -> Any:
        """``p`` with the generators of the prefix ``node`` set: a dict of monomials."""
        if node == 0:
            return p
        key = (id(p), node)
        found = self.partials.get(key)
        if found is not None:
            return found
        parent, gens, _ = self.parents[node]
        terms: dict[tuple[int, ...], Any] = {}
        for monomial, coefficient in self.at(p, parent).items():
            if any(monomial[g] for g in gens):
                coefficient = self._term(node, monomial, coefficient)
                monomial = tuple(0 if g in gens else e for g, e in enumerate(monomial))
            terms[monomial] = terms[monomial] + coefficient if monomial in terms else coefficient
        self.partials[key] = terms
        return terms

    def value(self, p: Any, node: int) -> Any:
        """``p`` at the point the prefix ``node`` sets every generator of: a rational.

        The last generators' terms are summed as they are met, without the dict of monomials the other levels keep.
        """
        key = (id(p), -node)
        found = self.partials.get(key)
        if found is None:
            parent = self.parents[node][0]
            total = sp.QQ(0)
            for monomial, coefficient in self.at(p, parent).items():
                total += self._term(node, monomial, coefficient)
            found = self.partials[key] = total
        return found


_MAX_DEGREE = 16  # the interpolation tries degrees up to this in each unknown, then leaves it to the field
_MAX_POINTS = 4000  # and grids of at most this many points


class _Axis:
    """One unknown of the interpolation: a symbolic angle (its sine and cosine) or a plain symbol."""

    def __init__(self, gens: list[int], angle: sp.Symbol | None, symbol: sp.Symbol | None, sine: int = 0) -> None:
        self.gens, self.angle, self.symbol, self.sine = gens, angle, symbol, sine

    def basis(self, m: int) -> list[tuple[int, int]]:
        """Exponents ``(i, j)``: ``sin^i cos^j`` (an angle: ``2m + 1`` of them) or ``symbol^j`` (``m + 1``)."""
        if self.angle is None:
            return [(0, j) for j in range(m + 1)]
        return [(0, j) for j in range(m + 1)] + [(1, j) for j in range(m)]

    def point(self, step: int) -> tuple[Any, ...]:
        """The ``step``-th sample value: a rational point of the circle (sin, cos), or a rational number."""
        t = sp.Rational(step, 2 * _MAX_DEGREE + 7)  # distinct, none at the angle pi
        if self.angle is None:
            return (sp.QQ(int(t.p) + int(t.q), int(t.q)),)
        s, c = 2 * t / (1 + t**2), (1 - t**2) / (1 + t**2)
        return (sp.QQ(int(s.p), int(s.q)), sp.QQ(int(c.p), int(c.q)))

    def value(self, point: tuple[Any, ...], i: int, j: int) -> Any:
        return point[0] ** j if self.angle is None else point[0] ** i * point[1] ** j

    def expression(self, i: int, j: int) -> sp.Expr:
        if self.angle is None:
            return self.symbol**j  # type: ignore[operator]
        return sp.sin(self.angle) ** i * sp.cos(self.angle) ** j


def _interpolated_solve(ring: Any, a: list[list[Any]], b: list[Any], values: _Values) -> list[sp.Expr] | None:
    """``a x = b`` where the entries are polynomials in symbolic angles' sines and cosines and in symbols.

    A regrouping coefficient is a polynomial in the sines and cosines of the twists and in the lengths (Khalil's
    grouping rules): in each angle a trigonometric polynomial of some degree ``m`` (``sum_j u_j cos^j x +
    sum_j v_j sin x cos^j x``, ``2m + 1`` weights), in each symbol an ordinary one. The system is solved exactly
    (rationals only) at rational points, the degree in each unknown found along a line (the others held at
    rational values: the fit of degree ``m`` checked at three more points), the weights fitted on the tensor grid
    of those degrees, and the fit checked at three points off the grid. ``None`` when the unknowns are of another
    kind or the degrees or the grid grow past their caps (then the field method runs instead).
    """
    from sympy.polys.matrices import DomainMatrix
    from sympy.polys.matrices.exceptions import DMNonInvertibleMatrixError

    atoms = list(ring.symbols)
    axes: list[_Axis] = []
    for k_, g in enumerate(atoms):
        if g.is_Symbol:
            axes.append(_Axis([k_], None, g))
        elif isinstance(g, sp.sin):
            partner = [q for q, h in enumerate(atoms) if h == sp.cos(g.args[0])]
            if not partner or not g.args[0].is_Symbol:
                return None
            axes.append(_Axis([k_, partner[0]], g.args[0], None))
        elif not (isinstance(g, sp.cos) and sp.sin(g.args[0]) in atoms):
            return None
    if not axes:
        return None
    k = len(b)

    memo: dict[tuple[Any, ...], list[Any] | None] = {}

    def solve(points: list[tuple[Any, ...]], last: int | None = None) -> list[Any] | None:
        """The exact solution at ``points`` (one per axis), the axis ``last`` (default: the last) set last."""
        key = tuple(points)
        if key not in memo:
            order = [d for d in range(len(axes)) if d != last] + ([] if last is None else [last])
            node = 0
            for d in order:
                node = values.node(node, tuple(axes[d].gens), points[d])
            matrix = DomainMatrix([[values.value(p, node) for p in row] for row in a], (k, k), sp.QQ)
            rhs = DomainMatrix([[values.value(p, node)] for p in b], (k, 1), sp.QQ)
            try:
                memo[key] = list(matrix.lu_solve(rhs).to_list_flat())
            except DMNonInvertibleMatrixError:
                memo[key] = None  # a point where the chosen rows happen to be dependent
        return memo[key]

    def matrix_of(axis: _Axis, basis: list[tuple[int, int]], steps: list[int]) -> Any:
        rows = [[axis.value(axis.point(t), i, j) for i, j in basis] for t in steps]
        return DomainMatrix(rows, (len(steps), len(basis)), sp.QQ)

    def fit(axis: _Axis, m: int, held: list[tuple[Any, ...]], which: int) -> bool:
        """Whether the solution along ``axis`` (the others held) is of degree ``m`` in it."""
        basis = axis.basis(m)
        steps: list[int] = []
        values: list[list[Any]] = []
        step = 0
        while len(steps) < len(basis) + 3 and step < 10 * (len(basis) + 3):
            step += 1
            points = list(held)
            points[which] = axis.point(step)
            x = solve(points, which)
            if x is not None:
                steps.append(step)
                values.append(x)
        if len(steps) < len(basis) + 3:
            return False
        n_ = len(basis)
        weights = matrix_of(axis, basis, steps[:n_]).lu_solve(DomainMatrix(values[:n_], (n_, k), sp.QQ))
        return bool(matrix_of(axis, basis, steps[n_:]).matmul(weights).to_list() == values[n_:])

    held = [axis.point(3 * _MAX_DEGREE + 1 + q) for q, axis in enumerate(axes)]  # generic values, off the grid
    degrees = []
    for which, axis in enumerate(axes):
        for m in range(_MAX_DEGREE + 1):
            if fit(axis, m, held, which):
                degrees.append(m)
                break
        else:
            return None
    bases = [axis.basis(m) for axis, m in zip(axes, degrees)]
    if math.prod(len(basis) for basis in bases) > _MAX_POINTS:
        return None
    # the tensor grid: along each axis, steps 1, 2, ... skipping none (a dependent point is refit as a failure)
    grids = [list(range(1, len(basis) + 1)) for basis in bases]
    inverses = [matrix_of(axis, basis, grid).inv().to_list() for axis, basis, grid in zip(axes, bases, grids)]
    import itertools

    table: dict[tuple[int, ...], list[Any]] = {}
    for index in itertools.product(*(range(len(g)) for g in grids)):
        x = solve([axis.point(grid[q]) for axis, grid, q in zip(axes, grids, index)])
        if x is None:
            return None
        table[index] = x
    # weights: the inverse of each axis's basis matrix applied along that axis
    for d, inverse in enumerate(inverses):
        new: dict[tuple[int, ...], list[Any]] = {}
        for index in table:
            acc = [sp.QQ(0)] * k
            for q in range(len(grids[d])):
                source = table[index[:d] + (q,) + index[d + 1 :]]
                w = inverse[index[d]][q]
                if w:
                    acc = [u + w * v for u, v in zip(acc, source)]
            new[index] = acc
        table = new
    terms = [[] for _ in range(k)]  # type: list[list[sp.Expr]]
    for index, weights in table.items():
        monomial = sp.Mul(*(axis.expression(*bases[d][index[d]]) for d, axis in enumerate(axes)))
        for r, w in enumerate(weights):
            if w:
                terms[r].append(sp.Rational(int(w.numerator), int(w.denominator)) * monomial)
    out = [sp.Add(*t) for t in terms]
    # checked exactly at three points off the grid
    for q in range(3):
        points = [axis.point(5 * _MAX_DEGREE + 3 + 7 * q + d) for d, axis in enumerate(axes)]
        x = solve(points)
        if x is None:
            continue
        at: dict[sp.Expr, Any] = {}
        for axis, point in zip(axes, points):
            if axis.angle is None:
                at[axis.symbol] = sp.Rational(int(point[0].numerator), int(point[0].denominator))
            else:
                at[sp.sin(axis.angle)] = sp.Rational(int(point[0].numerator), int(point[0].denominator))
                at[sp.cos(axis.angle)] = sp.Rational(int(point[1].numerator), int(point[1].denominator))
        if [e.xreplace(at) for e in out] != [sp.Rational(int(v.numerator), int(v.denominator)) for v in x]:
            return None
    return out


def _from_half_angle(e: sp.Expr, half: dict[sp.Symbol, sp.Dummy]) -> sp.Expr:
    """A rational function of ``t = tan(x/2)`` written in ``sin x`` and ``cos x``, for each angle ``x`` of ``half``.

    A polynomial ``P(t)`` of degree at most ``2m`` is ``(1 + t^2)^m`` times a unique combination of
    ``cos^j x`` and ``sin x cos^j x`` (``2m + 1`` of them, degree at most ``m``); numerator and denominator are each
    written so, and ``1 + t^2 = 2 / (1 + cos x)`` takes up the difference of their ``m``.
    """
    for x, t in half.items():
        if t not in e.free_symbols:
            continue
        num, den = sp.fraction(sp.cancel(e))
        parts = []
        powers = []
        for p in (num, den):
            poly = sp.Poly(p, t)
            m = (poly.degree() + 1) // 2
            basis = [(i, j) for j in range(m + 1) for i in (0, 1) if i + j <= m]
            columns = [
                sp.Poly(sp.expand((2 * t) ** i * (1 - t**2) ** j * (1 + t**2) ** (m - i - j)), t).all_coeffs()[::-1]
                for i, j in basis
            ]
            size = 2 * m + 1
            basis_matrix = sp.Matrix(
                size, size, lambda r, c, columns=columns: columns[c][r] if r < len(columns[c]) else 0
            )
            coeffs = poly.all_coeffs()[::-1]
            target = sp.Matrix([coeffs[r] if r < len(coeffs) else 0 for r in range(size)])
            weights = basis_matrix.inv() * target
            parts.append(sp.Add(*(w * sp.sin(x) ** i * sp.cos(x) ** j for w, (i, j) in zip(weights, basis))))
            powers.append(m)
        e = parts[0] / parts[1] * (2 / (1 + sp.cos(x))) ** (powers[0] - powers[1])
        if powers[0] <= powers[1] and not parts[1].has(sp.sin(x), sp.cos(x)):
            e = sp.expand(e)  # a polynomial in sin x and cos x: the usual case, a regrouping coefficient
    return e


def _grouping_entry(value: float) -> sp.Expr:
    """A numerical grouping coefficient: exact 0 and 1 (and other integers) as integers, else the float."""
    return sp.Integer(int(value)) if value.is_integer() else sp.Float(value, 17)


def base_regressor(arm: ArmModel) -> sp.Matrix:
    """``Y_base``: the independent columns of ``Y``, shape (n, r), with ``tau = Y_base pi_base``."""
    y = regressor(arm)
    cols = base_parameters(arm).columns
    return sp.Matrix(arm.n, len(cols), lambda i, k: y[i, cols[k]])


@cache
def base_inverse_dynamics(arm: ArmModel) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Expr, ...]]:
    """``tau = Y_base pi_base`` as a Newton-Euler with the base parameters as inputs: ``(symbols, torques)``.

    Each link's wrench about its frame origin is built from its parameters (``F = M dv + U MS``, ``N = J domega
    + omega x J omega + MS x dv``), in which the parameters that regroup into others are zero and each pivot is
    its base parameter's symbol (Khalil's customised inverse dynamics with base parameters); the backward pass
    is the inverse dynamics' own. The torques are atoms of the arm's program. This is the form in which the
    operation count of inverse dynamics with the inertial parameters as inputs is measured.
    """
    base = base_parameters(arm)
    symbols = tuple(sp.Symbol(name) for name in base.names)
    pi: list[sp.Expr] = [sp.S.Zero] * (PER_LINK * arm.n)
    for column, symbol in zip(base.columns, symbols):
        pi[column] = symbol
    prog = ne.recursion(arm).program
    forces, moments = [], []
    for i, motion in enumerate(ne.link_motions(arm, list(arm.dq), list(arm.ddq), gravity=True)):
        p = dict(zip(PARAMETERS, pi[PER_LINK * i : PER_LINK * (i + 1)]))
        inertia = sp.Matrix([[p["XX"], p["XY"], p["XZ"]], [p["XY"], p["YY"], p["YZ"]], [p["XZ"], p["YZ"], p["ZZ"]]])
        first = sp.Matrix([p["MX"], p["MY"], p["MZ"]])
        # dv's component k is multiplied by M and by the first moments about the other two axes; when two or more
        # of them are parameters and the component is a number times an atom, that product is held once
        dv = sp.Matrix(
            [
                prog.scaled(e) if sum(f != 0 for f in (p["M"], *first[:k], *first[k + 1 :])) >= 2 else e
                for k, e in enumerate(motion.dv)
            ]
        )
        forces.append(prog.vector(p["M"] * dv + motion.u * first))
        euler = euler_moment(prog, inertia, motion.omega, motion.domega)
        moments.append(prog.vector(euler + cross(first, dv)))
    zero = sp.zeros(3, 1)
    tau = ne.transmit(arm, forces, moments, [zero] * arm.n)
    out = []
    for i, t in enumerate(tau):
        p = dict(zip(PARAMETERS, pi[PER_LINK * i : PER_LINK * (i + 1)]))
        drive = p["Ia"] * arm.ddq[i] + p["Fv"] * arm.dq[i] + p["Fc"] * sp.sign(arm.dq[i])
        out.append(prog.let(t + drive))
    return symbols, tuple(out)


def clear_caches() -> None:
    """Forget the derived regressor (it lives in the arm's program, which ``newton_euler.clear_caches`` resets)."""
    regressor.cache_clear()
    base_parameters.cache_clear()
    base_inverse_dynamics.cache_clear()
