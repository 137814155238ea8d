"""Samples of a program: exact at rational states, in floating point at random ones, and their numerical rank.

The base parameters (``derive.regressor``) are found from samples of the regressor ``Y``. Exact samples sample
each revolute joint's whole angle on a rational point of the unit circle (``sample_values``) and evaluate the
program in a sparse polynomial ring over the rationals in what stays unknown (``evaluate_polys``: a symbolic length,
``sin(al)``, ``cos(al)``; ``expand`` on expression trees had swelled past any budget once a twist was shared by
three joints), kept reduced by ``sin^2 = 1 - cos^2`` (``Circle``); a float angle beside the symbols is the angle
of a rational point of the unit circle within 1e-30 of it (``circle_point``), so that the samples stay rational.
Floating-point samples walk the program once for any number of states (``numeric``), and the columns that add to
their numerical rank, in order, are the pivots (``numerical_pivots``).
"""

from __future__ import annotations

import math
import random
from typing import Any

import sympy as sp

from derive.model import ArmModel


def rational(e: sp.Expr) -> sp.Expr:
    """``e`` with every float replaced by the exact decimal it was written as (0.4318 -> 2159/5000)."""
    floats = e.atoms(sp.Float)
    return e.xreplace({f: sp.Rational(str(f)) for f in floats}) if floats else e


def decimal(e: sp.Expr) -> sp.Expr:
    """``e`` with every non-integer rational as a 17-digit float (the double the generated code reads)."""
    fractions = [r for r in e.atoms(sp.Rational) if not r.is_Integer]
    return e.xreplace({r: sp.Float(r, 17) for r in fractions}) if fractions else e


def _unit_circle_point(rng: random.Random) -> tuple[sp.Rational, sp.Rational]:
    """A random rational point (cos, sin) of the unit circle."""
    t = sp.Rational(rng.randint(-40, 40), rng.randint(1, 40))
    return (1 - t**2) / (1 + t**2), 2 * t / (1 + t**2)


def sample_values(arm: ArmModel, rng: random.Random) -> tuple[dict[sp.Expr, sp.Expr], dict[sp.Symbol, sp.Expr]]:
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


def evaluate(
    assignments: list[tuple[sp.Symbol, sp.Expr]],
    outputs: list[sp.Expr],
    trig: dict[sp.Expr, sp.Expr],
    symbols: dict[sp.Symbol, sp.Expr],
) -> list[sp.Expr]:
    """The outputs of a program at exact values; the remaining symbols (D-H constants, gravity) stay symbols."""
    _, polys = evaluate_polys(assignments, outputs, trig, symbols)
    return [p.as_expr() for p in polys]


def evaluate_polys(
    assignments: list[tuple[sp.Symbol, sp.Expr]],
    outputs: list[sp.Expr],
    trig: dict[sp.Expr, sp.Expr],
    symbols: dict[sp.Symbol, sp.Expr],
    ring: Any = None,
) -> tuple[Any, list[Any]]:
    """``evaluate``'s outputs as elements of a polynomial ring over the rationals (``ring``, or a new one).

    Each value is a polynomial over the rationals in what remains (a symbolic length, ``sin(al)``, ``cos(al)``),
    held in SymPy's sparse polynomial ring: adding and multiplying polynomials there is what ``expand`` did on
    expression trees, at a small fraction of the cost (a twist shared by three joints: minutes to a second).
    """
    angles = {q: v for q, v in trig.items() if q.is_Symbol}
    functions = {f: v for f, v in trig.items() if not f.is_Symbol}
    assigned = {lhs for lhs, _ in assignments}

    def expanded(f: sp.Expr) -> sp.Expr:
        # sin(phi_2 + phi_3) = sin phi_2 cos phi_3 + cos phi_2 sin phi_3, then the sampled values
        return rational(sp.expand_trig(f.xreplace(angles)).xreplace(functions))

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
    circle = Circle(ring)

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


class Circle:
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
        """``p`` with every even power of a sine written in its cosine: linear in each sine."""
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


def circle_point(x: sp.Expr) -> tuple[sp.Rational, sp.Rational]:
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


def float_value(p: Any, point: list[float], powers: dict[tuple[int, int], float] | None = None) -> float:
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


def numeric(e: sp.Basic, values: dict[sp.Basic, Any]) -> Any:
    """``e`` evaluated with NumPy on arrays of samples (one walk of the tree, whatever their number)."""
    import numpy as np

    if e.is_Symbol:
        return values[e]
    if e.is_number:
        return float(e)  # type: ignore[arg-type]
    args = [numeric(a, values) for a in e.args]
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


# A column is independent when Gram-Schmidt leaves more than this fraction of its norm; a column whose norm is below
# ZERO of the largest is zero (its parameter never moves a joint).
RANK_TOLERANCE = 1e-8
ZERO = 1e-10


def numerical_pivots(w: Any) -> tuple[list[int], Any]:
    """The columns of ``w`` that add to its numerical rank, in order, and ``K`` with ``w = w[:, columns] K``."""
    import numpy as np

    p = w.shape[1]
    norms = np.linalg.norm(w, axis=0)
    largest = float(norms.max())
    basis = np.zeros((w.shape[0], 0))
    columns: list[int] = []
    for k in range(p):
        if norms[k] <= ZERO * largest:
            continue
        v = w[:, k].copy()
        for _ in range(2):  # twice is enough (Kahan): the residual is then orthogonal to the basis
            v -= basis @ (basis.T @ v)
        if np.linalg.norm(v) > RANK_TOLERANCE * norms[k]:
            columns.append(k)
            basis = np.column_stack([basis, v / np.linalg.norm(v)])
    k_matrix = np.linalg.lstsq(w[:, columns], w, rcond=None)[0]
    k_matrix[np.abs(k_matrix) < ZERO] = 0.0
    for r, c in enumerate(columns):
        k_matrix[:, c] = 0.0
        k_matrix[r, c] = 1.0
    return columns, k_matrix
