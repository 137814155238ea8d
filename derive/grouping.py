"""Exact grouping coefficients where the geometry holds a symbolic angle: link by link, as Khalil's rules regroup.

Exact row reduction over rational functions of a symbolic angle crawled (a 2-joint arm with a symbolic twist took
222 CPU-s, and with the symbol shared by two joints did not finish in 30 minutes). ``derive.regressor`` finds the
pivots numerically at random values of the symbols; ``regroup`` finds the coefficients exactly, link by link as
Khalil's grouping rules regroup them: each column that is not a pivot is, identically in the state, a combination
of a few earlier columns of its own link and of the ``window`` links before it (``_relation``). Those few
coefficients, polynomials of low degree in the twists' sines and cosines and in the lengths, solve a small system of
exact samples of ``Y`` (``ExactSamples``: built one state at a time as the systems need rows, the rows chosen where
the system is best conditioned numerically), and the column's grouping ``K`` is that combination of the groupings
of the columns it names, composed in the polynomial ring. Where the columns of the window do not hold the column,
or hold it only with a rational function (a column of the window that carries one of an earlier link divided by a
sine), the window widens by a link, up to every earlier column (``window=None`` starts there): the column's ``K``
in terms of the pivots at once. Solved so for every column, a 6-joint arm with two twists and a shared length was
one system of 31 unknowns of degree 6 in a twist at 351 points (its base parameters took 40 s, a 7-joint arm's
127 s); link by link the systems have at most 10 unknowns of degree at most 2 (4.5 s and 7.5 s, the same ``K``).

Each small system is solved by interpolation (``_interpolated_solve``): in exact rationals at rational points, its
degree in each unknown found, its weights fitted on a tensor grid and checked off the grid (the samples evaluated
one unknown at a time, each partial result shared by every solve: ``_Values``); only where that fails with every
earlier column does a solve over rational functions of ``tan(al / 2)`` run (``_exact_solve``). Every coefficient is
checked against the numerical one.
"""

from __future__ import annotations

import math
import random
from typing import Any

import sympy as sp

from derive import sampling
from derive.model import ArmModel


def regroup(
    name: str, w: Any, columns: list[int], k_numeric: Any, samples: ExactSamples, per_link: int, window: int | None
) -> sp.Matrix:
    """``K`` (pivot rows, every column) with ``Y = Y[:, columns] K`` at every value of the symbols; see the module.

    ``w``: floating-point samples of ``Y`` at the symbols' values ``samples.at``; ``columns`` and ``k_numeric``:
    its numerical pivots and grouping (``sampling.numerical_pivots``); ``per_link``: columns of ``Y`` per link.
    """
    import numpy as np

    p = w.shape[1]
    ring = samples.ring
    circle = sampling.Circle(ring)
    evaluated = _Values()
    norms = np.linalg.norm(w, axis=0)
    nonzero = [k for k in range(p) if norms[k] > sampling.ZERO * float(norms.max())]
    # each column's grouping: pivot row -> a polynomial of the ring (an expression where the field method found a
    # rational function, every earlier column at once)
    grouping_of: dict[int, dict[int, Any]] = {c: {r: ring.one} for r, c in enumerate(columns)}
    for c in nonzero:
        if c in columns or not k_numeric[:, c].any():
            continue
        first = 0 if window is None else max(c // per_link - window, 0)
        while True:
            support = _relation(w, nonzero, c, first * per_link)
            x = None
            if support is not None:
                chosen = samples.rows_for(support, c)
                a = [[samples.rows[i][b] for b in support] for i in chosen]
                rhs = [samples.rows[i][c] for i in chosen]
                x = _interpolated_solve(ring, a, rhs, evaluated) if first else _exact_solve(ring, a, rhs, evaluated)
            if x is not None:
                break
            if first == 0:
                raise AssertionError(f"{name}: column {c} is no combination of the earlier ones exactly")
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
    grouping = sp.zeros(len(columns), p)
    for c, entries in grouping_of.items():
        for r in range(len(columns)):
            coefficient = sampling.decimal(entries[r].as_expr()) if r in entries else sp.Integer(0)
            check = float(coefficient.xreplace(samples.at).evalf(17))
            if not abs(check - k_numeric[r, c]) <= 1e-7 * max(1.0, abs(k_numeric[r, c])):
                raise AssertionError(
                    f"{name}: the exact regrouping of column {c} into {columns[r]} ({check}) is not the "
                    f"numerical one ({k_numeric[r, c]})"
                )
            grouping[r, c] = coefficient
    return grouping


def _polynomial(ring: Any, e: sp.Expr) -> Any:
    """``e`` as a polynomial of ``ring``, or ``e`` itself where it is a rational function."""
    try:
        return ring(e)
    except ValueError:
        return e


def _relation(w: Any, nonzero: list[int], c: int, start: int) -> list[int] | None:
    """The columns from ``start`` on and before ``c`` whose combination column ``c`` of ``w`` is, or ``None``.

    The nonzero ones are taken in order and kept while they add to the numerical rank (Gram-Schmidt, as
    ``sampling.numerical_pivots``), so that the combination is unique; ``None`` when the kept ones do not hold
    ``c``. Of the combination only the columns with a coefficient are returned.
    """
    import numpy as np

    norms = np.linalg.norm(w, axis=0)
    kept: list[int] = []
    basis = np.zeros((w.shape[0], 0))
    for b in [b for b in nonzero if start <= b < c] + [c]:
        v = w[:, b].copy()
        for _ in range(2):  # twice is enough (Kahan): the residual is then orthogonal to the basis
            v -= basis @ (basis.T @ v)
        independent = np.linalg.norm(v) > sampling.RANK_TOLERANCE * norms[b]
        if b == c:
            if independent:
                return None
            break
        if independent:
            kept.append(b)
            basis = np.column_stack([basis, v / np.linalg.norm(v)])
    coefficients = np.linalg.lstsq(w[:, kept], w[:, c], rcond=None)[0]
    return [b for b, x in zip(kept, coefficients) if abs(x) > sampling.ZERO]


class ExactSamples:
    """Exact samples of ``Y`` at random rational states, polynomials in what stays unknown, built as they are needed.

    Each sample is the regressor's program evaluated in the polynomial ring (``sampling.evaluate_polys``), the bulk
    of the cost, so a state is added only when the rows so far do not determine a relation.
    """

    def __init__(
        self,
        exact: ArmModel,
        program: tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]],
        constants: dict[sp.Basic, float],
        most: int,
    ) -> None:
        """Samples of ``exact`` (the arm with exact decimals) and its program (the assignments and outputs of ``Y``).

        The outputs are ``Y`` row-major, ``n x p``; ``constants`` the symbols' values at which the rows are chosen;
        ``most`` the samples allowed.
        """
        import numpy as np

        self.exact, self.most = exact, most
        self.assignments, self.outputs = program
        self.n = exact.n
        self.p = len(self.outputs) // self.n
        # The sines and cosines of numbers (a float twist, 1.5708, written exactly as 19635/12500) are irrational:
        # exact arithmetic on them crawled, and as symbols of their own they were two more unknowns for the
        # interpolation. Each such angle x is instead the angle of a rational point of the unit circle within 1e-30
        # of it (``sampling.circle_point``): the samples stay rational and keep sin^2 + cos^2 = 1 exactly, and a
        # grouping coefficient, a polynomial in that point, is the coefficient at x to far below a double's rounding.
        numbers = {f for _, rhs in self.assignments for f in rhs.atoms(sp.sin, sp.cos) if not f.free_symbols}
        self.on_circle: dict[sp.Expr, sp.Expr] = {}
        for x in sorted({f.args[0] for f in numbers}, key=sp.default_sort_key):
            self.on_circle[sp.sin(x)], self.on_circle[sp.cos(x)] = sampling.circle_point(x)
        self.at = {s: sp.Float(v, 17) for s, v in constants.items()}
        self.rng = random.Random(20261215)  # fixed: the generated text must not change between runs
        self.rows: list[list[Any]] = []
        self.numeric = np.zeros((0, self.p))
        self.powers: dict[tuple[int, int], float] = {}
        self.ring: Any = None
        self._add()

    def _add(self) -> None:
        import numpy as np

        trig, state = sampling.sample_values(self.exact, self.rng)
        values: dict[sp.Symbol, Any] = {**state, **self.on_circle}  # type: ignore[dict-item]
        self.ring, polys = sampling.evaluate_polys(self.assignments, self.outputs, trig, values, self.ring)
        if not self.rows:
            self.point = [float(sp.sympify(g).xreplace(self.at).evalf(17)) for g in self.ring.symbols]
        new = [polys[i * self.p : (i + 1) * self.p] for i in range(self.n)]
        self.rows += new
        self.numeric = np.vstack(
            [self.numeric, [[sampling.float_value(e, self.point, self.powers) for e in row] for row in new]]
        )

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
            if len(self.rows) >= self.most * self.n:
                raise AssertionError(f"{self.exact.name}: no exact rows determine the regrouping of column {c}")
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
