"""Straight-line programs: the representation that keeps a recursive derivation linear in the number of joints.

A ``Program`` is an ordered list of assignments ``t = expr`` in which every ``expr`` is small and reads only
the inputs and earlier temporaries. ``let`` adds one, unless the expression is an atom (a number or a symbol,
which is returned as it is: zeros and ones propagate through the recursion by SymPy's own arithmetic) or an
expression already assigned (hash-consing: the same expression is computed once). Nothing is ever expanded, so
the size of a program grows with the number of joints as the recursion does, never with the size of the
expanded closed form.

``derivatives`` differentiates a program in forward mode (one new assignment per temporary that depends on a
variable, every direction in one walk), which gives the Christoffel symbols of a mass matrix computed by a
recursion and the partial derivatives of the inverse dynamics.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import sympy as sp

Assignment = tuple[sp.Symbol, sp.Expr]


class Program:
    """An ordered list of assignments ``(temporary, expression)``; see the module docstring."""

    def __init__(self) -> None:
        self.assignments: list[Assignment] = []
        self._memo: dict[sp.Expr, sp.Symbol] = {}
        self._defs: dict[sp.Symbol, sp.Expr] = {}

    def let(self, expr: sp.Expr | float | int) -> sp.Expr:
        """``expr`` as an atom: itself when it is a number, a symbol or minus one, else its temporary."""
        e = factor_coefficients(sp.sympify(expr))
        if e.is_Atom:
            return e
        if isinstance(e, sp.Mul) and len(e.args) == 2 and e.args[0].is_Number and e.args[1].is_Atom:
            return e  # -t, 2*t: no temporary for a scaled atom
        if e in self._memo:
            return self._memo[e]
        coeff, rest = e.as_coeff_Mul()
        if coeff == -1 and isinstance(rest, sp.Mul):
            return -self.let(rest)  # -a*b: the product is held once, whatever its sign where it is first met
        if coeff == -1 and rest in self._memo:
            return -self._memo[rest]
        if isinstance(e, sp.Add) and -e in self._memo:  # a - b when b - a is held
            return -self._memo[-e]
        return self._assign(e)

    def _assign(self, e: sp.Expr) -> sp.Symbol:
        sym = sp.Symbol(f"t{len(self.assignments)}")  # no assumptions: they cost more than they help here
        self.assignments.append((sym, e))
        self._memo[e] = sym
        self._defs[sym] = e
        return sym

    def scaled(self, expr: sp.Expr) -> sp.Expr:
        """``let``, except that a number times an atom, ``c t`` with ``|c| != 1``, is held as a temporary too.

        For a factor that several symbols multiply (``MY2 (0.43 t)`` and ``MX2 (0.43 t)``): each of those
        products then costs one multiplication instead of two.
        """
        e = sp.sympify(expr)
        if not (isinstance(e, sp.Mul) and len(e.args) == 2 and e.args[0].is_Number and e.args[1].is_Atom):
            return self.let(e)
        c, atom = e.args
        if abs(c) == 1:
            return e
        key = sp.Mul(abs(c), atom)
        sym = self._memo.get(key) or self._assign(key)
        return sym if c > 0 else -sym

    def vector(self, entries: Iterable[sp.Expr]) -> sp.Matrix:
        """A column vector whose entries are ``let`` of ``entries``."""
        return sp.Matrix([self.let(e) for e in entries])

    def matrix(self, m: sp.MatrixBase) -> sp.Matrix:
        """``let`` of every entry of ``m``, same shape."""
        return sp.Matrix(m.rows, m.cols, [self.let(e) for e in m])

    def definition(self, sym: sp.Symbol) -> sp.Expr | None:
        """The expression assigned to the temporary ``sym`` (``None`` for an input)."""
        return self._defs.get(sym)

    def derivatives(
        self,
        outputs: Sequence[sp.Expr],
        variables: Sequence[sp.Symbol],
        known: dict[sp.Expr, sp.Expr],
        held: Iterable[sp.Symbol] = (),
    ) -> list[list[sp.Expr]]:
        """``d outputs / d v`` for every ``v`` of ``variables`` (forward mode, all directions in one pass).

        Each assignment is visited once for all of them (its free symbols, the costly part of a visit in SymPy,
        found once): a Jacobian of ``k`` columns costs one walk over the program, not ``k`` (a walk per variable
        took the Coriolis matrix of a 7-joint arm 64 of its 118 profiled seconds). Only the assignments the
        outputs read are differentiated. ``known`` maps functions of the variables to the atoms that already
        hold them (``cos(q1) -> t3``), so that the derivative of ``sin(q1)`` reads the existing ``cos(q1)``.
        ``held`` are temporaries taken as independent of the variables (a partial derivative at a point that a
        function of the variables gives: ``d ID/d q`` at ``ddq = FD(q, dq, tau)``): their derivative is zero, and
        what they read is not differentiated.
        """
        outputs = [sp.sympify(e) for e in outputs]
        fixed = frozenset(held)
        free: dict[sp.Basic, frozenset[sp.Basic]] = {}
        cone: set[sp.Basic] = set()  # the temporaries the outputs read, directly or through others
        stack = [s for e in outputs for s in e.free_symbols]
        while stack:
            s = stack.pop()
            if s in cone:
                continue
            cone.add(s)
            d = None if s in fixed else self._defs.get(s)
            if d is not None:
                free[s] = frozenset(d.free_symbols)
                stack.extend(free[s])
        tangents: list[dict[sp.Basic, sp.Expr]] = [{v: sp.S.One} for v in variables]
        depends: dict[sp.Basic, tuple[int, ...]] = {v: (k,) for k, v in enumerate(variables)}
        for sym, expr in list(self.assignments):
            if sym not in cone or sym in fixed:
                continue  # the outputs do not read it (its derivative would be dead code), or it is held
            directions = sorted({k for s in free[sym] for k in depends.get(s, ())})
            if not directions:
                continue
            nonzero = []
            for k in directions:
                value = self.let(_forward(expr, tangents[k], known))
                if value != 0:
                    tangents[k][sym] = value
                    nonzero.append(k)
            if nonzero:
                depends[sym] = tuple(nonzero)
        return [[self.let(_forward(e, tangent, known)) for e in outputs] for tangent in tangents]


def _forward(expr: sp.Expr, tangent: dict[sp.Basic, sp.Expr], known: dict[sp.Expr, sp.Expr]) -> sp.Expr:
    """The directional derivative of one small expression, given the tangents of its atoms (chain rule).

    Written out for the forms a program holds (sums, products, integer powers, sines and cosines), because
    SymPy's general ``diff`` costs a hundred times more on them.
    """
    if expr.is_Atom:
        return tangent.get(expr, sp.S.Zero)
    if isinstance(expr, sp.Add):
        return sp.Add(*[_forward(a, tangent, known) for a in expr.args])
    if isinstance(expr, sp.Mul):
        args = expr.args
        terms = []
        for i, a in enumerate(args):
            d = _forward(a, tangent, known)
            if d != 0:
                terms.append(sp.Mul(*args[:i], d, *args[i + 1 :]))
        return sp.Add(*terms)
    if isinstance(expr, sp.Pow) and expr.exp.is_Number:
        d = _forward(expr.base, tangent, known)
        return expr.exp * expr.base ** (expr.exp - 1) * d if d != 0 else sp.S.Zero
    if isinstance(expr, (sp.sin, sp.cos)):
        d = _forward(expr.args[0], tangent, known)
        if d == 0:
            return sp.S.Zero
        other = sp.cos(expr.args[0]) if isinstance(expr, sp.sin) else -sp.sin(expr.args[0])
        return other.xreplace(known) * d
    d = sp.S.Zero  # any other form: SymPy's rule, through a stand-in symbol per atom
    for s in expr.free_symbols:
        if s in tangent:
            d += sp.diff(expr, s) * tangent[s]
    return d.xreplace(known)


def factor_coefficients(expr: sp.Expr) -> sp.Expr:
    """A sum with terms of a common numeric coefficient written as that coefficient times their sum.

    ``0.43 a + 0.43 b + c`` becomes ``0.43 (a + b) + c``: one multiplication fewer per repeated coefficient.
    SymPy keeps ``c (a + b)`` unexpanded (a number times a sum is distributed only when the sum holds numbers,
    which these never do, having no two terms of one symbol part). Only the top level of ``expr`` is changed.
    """
    if not isinstance(expr, sp.Add):
        return expr
    groups: dict[sp.Expr, list[sp.Expr]] = {}
    for term in expr.args:
        coeff, rest = term.as_coeff_Mul()
        if coeff.is_Number and coeff not in (1, -1) and not rest.is_Number:
            groups.setdefault(abs(coeff), []).append(term)
    repeated = {c: terms for c, terms in groups.items() if len(terms) > 1}
    if not repeated:
        return expr
    taken = {t for terms in repeated.values() for t in terms}
    rest = [t for t in expr.args if t not in taken]
    factored = []
    for c, terms in sorted(repeated.items(), key=lambda kv: sp.default_sort_key(kv[0])):
        inner = []
        for t in terms:
            coeff, part = t.as_coeff_Mul()
            inner.append(part if coeff > 0 else -part)
        factored.append(sp.Mul(c, sp.Add(*inner), evaluate=False))
    return sp.Add(*rest, *factored)


def prune(assignments: Sequence[Assignment], outputs: Sequence[sp.Expr]) -> list[Assignment]:
    """The assignments ``outputs`` need (dead-code elimination), in their order."""
    needed: set[sp.Basic] = set()
    for e in outputs:
        needed |= sp.sympify(e).free_symbols
    keep: list[Assignment] = []
    for sym, expr in reversed(assignments):
        if sym in needed:
            keep.append((sym, expr))
            needed |= expr.free_symbols
    keep.reverse()
    return keep


def operation_count(assignments: Sequence[Assignment], outputs: Sequence[sp.Expr]) -> int:
    """Arithmetic operations of a program (SymPy's ``count_ops`` of every right-hand side and output)."""
    return int(sum(sp.count_ops(e) for _, e in assignments) + sum(sp.count_ops(sp.sympify(e)) for e in outputs))


def arithmetic_count(assignments: Sequence[Assignment], outputs: Sequence[sp.Expr]) -> tuple[int, int, int]:
    """``(multiplications, additions, other)`` of a program, counted as a compiler would execute it.

    A sum of k terms is k - 1 additions (a subtraction is an addition); a product of k factors is k - 1
    multiplications, a factor -1 is not one (it turns the enclosing addition into a subtraction, or is a sign
    flip); ``x**2`` is one multiplication; divisions, square roots, sines and cosines are ``other``. This is the
    convention of the published operation counts of inverse dynamics (multiplications + additions).
    """
    muls = adds = other = 0

    def walk(e: sp.Basic) -> None:
        nonlocal muls, adds, other
        if e.is_Atom:
            return
        if isinstance(e, sp.Add):
            adds += len(e.args) - 1
        elif isinstance(e, sp.Mul):
            factors = [a for a in e.args if a != -1]
            muls += max(len(factors) - 1, 0)
        elif isinstance(e, sp.Pow) and e.exp.is_Integer and 2 <= e.exp <= 4:
            muls += int(e.exp) - 1
        else:
            other += 1
        for a in e.args:
            walk(a)

    for _, e in assignments:
        walk(e)
    for e in outputs:
        walk(sp.sympify(e))
    return muls, adds, other
