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
the coefficients exactly, link by link as Khalil's grouping rules regroup them (``_grouped_base_parameters``, the
method in ``derive.grouping``: a 7-joint arm with two symbolic twists and a shared length in 7.5 s). The samples,
exact and in floating point, and their numerical rank are ``derive.sampling``'s.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, replace
from functools import cache
from typing import Any

import sympy as sp
from sympy.polys.matrices import DomainMatrix

from derive import grouping, sampling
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


def _exact(arm: ArmModel) -> ArmModel:
    """``arm`` with every float of its D-H table and gravity written as the exact decimal it was typed as.

    The regressor of the arm itself folds products of floats while it is built (``0.4318**2`` rounded), which
    breaks the columns' exact relations by an ulp; the exact arm keeps them exact.
    """
    rows = tuple(
        replace(
            r,
            rotation=r.rotation.applyfunc(sampling.rational),
            translation=r.translation.applyfunc(sampling.rational),
            d=sampling.rational(r.d),
            theta=sampling.rational(r.theta),
        )
        if isinstance(r, Placement)
        else replace(
            r,
            a=sampling.rational(r.a),
            alpha=sampling.rational(r.alpha),
            d=sampling.rational(r.d),
            theta=sampling.rational(r.theta),
        )
        for r in arm.dh
    )
    return replace(
        arm,
        dh=rows,
        gravity=sp.ImmutableMatrix(arm.gravity.applyfunc(sampling.rational)),
        tool=sp.ImmutableMatrix(arm.tool.applyfunc(sampling.rational)),
        base=sp.ImmutableMatrix(arm.base.applyfunc(sampling.rational)),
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
        trig, symbols = sampling.sample_values(arm, rng)
        values = sampling.evaluate(assignments, outputs, trig, symbols)
        angles = {s for f in trig if isinstance(f, sp.sin) for s in f.free_symbols}
        joint_symbols = set(arm.q) | set(arm.dq) | set(arm.ddq) | angles
        left = set().union(*(sp.sympify(v).free_symbols for v in values)) & joint_symbols
        if left:
            raise AssertionError(f"{arm.name}: the regressor still depends on {sorted(map(str, left))} at a sample")
        rows += [values[i * p : (i + 1) * p] for i in range(n)]
    reduced, pivots = DomainMatrix.from_Matrix(sp.Matrix(rows)).to_field().rref()
    # Exact decimals back to floats (17 digits, so the generated code reads the same double).
    k = reduced.to_Matrix()[: len(pivots), :].applyfunc(lambda e: sampling.decimal(sp.factor(e)))
    names = []
    base = parameter_names(arm)
    for r, c in enumerate(pivots):
        regrouped = any(k[r, j] != 0 for j in range(p) if j != c)
        names.append(base[c] + ("R" if regrouped else ""))
    return BaseParameters(tuple(int(c) for c in pivots), tuple(names), k)


_SIGNIFICANT = 12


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
        values[lhs] = sampling.numeric(rhs, values)
    w = np.stack(
        [np.broadcast_to(np.asarray(sampling.numeric(sp.sympify(e), values), float), samples) for e in outputs]
    )
    return w.reshape(n, p, samples).transpose(2, 0, 1).reshape(samples * n, p)


def _named(arm: ArmModel, columns: list[int], k: sp.Matrix) -> BaseParameters:
    base = parameter_names(arm)
    names = []
    for r, c in enumerate(columns):
        regrouped = any(k[r, j] != 0 for j in range(k.cols) if j != c)
        names.append(base[c] + ("R" if regrouped else ""))
    return BaseParameters(tuple(columns), tuple(names), k)


def _numerical_base_parameters(arm: ArmModel) -> BaseParameters:
    """The base parameters from floating-point samples of ``Y`` (see the module docstring)."""
    import numpy as np

    w = _numeric_samples(arm, {})
    p = w.shape[1]
    columns, k_matrix = sampling.numerical_pivots(w)
    k_matrix = np.array([[float(f"{v:.{_SIGNIFICANT}g}") for v in row] for row in k_matrix])
    residual = np.linalg.norm(w - w[:, columns] @ k_matrix) / max(float(np.linalg.norm(w)), 1e-300)
    if not residual <= 1e-9:
        raise AssertionError(f"{arm.name}: the numerical base parameters reproduce Y only to {residual:.2e}")
    k = sp.Matrix(len(columns), p, lambda r, c: _grouping_entry(float(k_matrix[r, c])))
    return _named(arm, columns, k)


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


def _grouped_base_parameters(arm: ArmModel, window: int | None = 1) -> BaseParameters:
    """A symbol in an angle (or a float angle beside a symbol): numerical pivots, exact coefficients.

    The pivots are the numerical method's at random values of the symbols; the coefficients are found exactly, link
    by link as Khalil's grouping rules regroup them, ``window`` links back at first (``derive.grouping``).
    """
    symbols = _geometry_symbols(arm)
    constants = _generic_values(arm, symbols)
    w = _numeric_samples(arm, constants)
    columns, k_numeric = sampling.numerical_pivots(w)
    exact = _exact(arm)
    y = regressor(exact)
    outputs = list(y)
    program = (prune(ne.recursion(exact).program.assignments, outputs), outputs)
    samples = grouping.ExactSamples(exact, program, constants, math.ceil(y.cols / arm.n) + _EXTRA_SAMPLES)
    return _named(arm, columns, grouping.regroup(arm.name, w, columns, k_numeric, samples, PER_LINK, window))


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
