"""The inertial terms of one link in a straight-line program: Euler's equations and Khalil's ``U``.

Each is written so that the program holds every product once and a symbolic parameter multiplies once
(Khalil and Kleinfinger's customised Newton-Euler). ``derive.newton_euler`` builds the passes of the recursion
from them, and ``derive.regressor`` the wrench of each unit inertial parameter.
"""

from __future__ import annotations

import sympy as sp

from derive.program import Program, arithmetic_count


def cross(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    """``a x b`` of two 3-vectors, unexpanded."""
    return sp.Matrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _products(prog: Program, omega: sp.Matrix) -> dict[tuple[int, int, int], sp.Expr]:
    """The six products of the angular velocity's components, by exponent: ``(2, 0, 0) -> wx^2``, ..."""
    wx, wy, wz = omega
    return {
        (2, 0, 0): prog.let(wx * wx),
        (0, 2, 0): prog.let(wy * wy),
        (0, 0, 2): prog.let(wz * wz),
        (1, 1, 0): prog.let(wx * wy),
        (1, 0, 1): prog.let(wx * wz),
        (0, 1, 1): prog.let(wy * wz),
    }


_W = sp.symbols("w_x w_y w_z", real=True)
_A = sp.symbols("a_x a_y a_z", real=True)


def euler_moment(prog: Program, inertia: sp.Matrix, omega: sp.Matrix, domega: sp.Matrix) -> sp.Matrix:
    """Euler's equations ``J domega + omega x (J omega)``, grouped so that each inertia parameter multiplies once.

    Each component is linear in the entries of ``J`` and in the angular acceleration and the six products of
    the angular velocity: ``XX ax + XY (ay - wx wz) + XZ (az + wx wy) + (ZZ - YY) wy wz + YZ (wy^2 - wz^2)``
    for x. The kinematic factors are entries of Khalil's ``U`` (or differences of its diagonal), which the
    program already holds; a parameter that is a symbol multiplies the sum of its terms once, and numbers of
    equal magnitude are factored out (``factor_coefficients``). Six multiplications per component for a
    symbolic ``J`` (five when ``ZZ - YY`` is a number), instead of eight by the matrix products and the cross.
    """
    products = _products(prog, omega)
    w, a = sp.Matrix(_W), sp.Matrix(_A)
    j = sp.Matrix(inertia)
    out = []
    for component in j * a + cross(w, j * w):
        poly = sp.Poly(sp.expand(component), *_W, *_A)
        by_symbol: dict[sp.Expr, list[sp.Expr]] = {}
        rest = []
        for exps, coeff in poly.terms():
            if coeff == 0:  # the zero polynomial's one term
                continue
            k = exps[3:].index(1) if any(exps[3:]) else -1
            kinematic = domega[k] if k >= 0 else products[exps[:3]]
            sign, symbol = coeff.as_coeff_Mul()
            if symbol.is_Symbol and abs(sign) == 1:
                by_symbol.setdefault(symbol, []).append(sign * kinematic)
            else:
                rest.append(coeff * kinematic)
        grouped = [s * prog.let(cancelling_sum(prog, terms)) for s, terms in by_symbol.items()]
        out.append(sp.Add(*rest, *grouped))
    return prog.vector(out)


def cancelling_sum(prog: Program, terms: list[sp.Expr]) -> sp.Expr:
    """``sum(terms)``, with a term ``+-t`` replaced by its definition when that cancels another term.

    When the previous link's angular velocity is normal to joint i's axis, ``w_axis = dq_i`` and the turn
    ``w' x z dq_i`` of the angular acceleration is itself a product of the angular velocity's components: U's
    entry ``wx wz + domega_y`` is then ``(R^T domega_{i-1})_y`` alone, already held, at no cost.
    """
    total = sp.Add(*terms)
    for term in terms:
        sign, atom = term.as_coeff_Mul()
        d = prog.definition(atom) if isinstance(atom, sp.Symbol) and abs(sign) == 1 else None
        if isinstance(d, sp.Add):
            expanded = total - term + sign * d
            if sum(arithmetic_count([], [expanded])) < sum(arithmetic_count([], [total])):
                total = expanded
    return total


def u_matrix(prog: Program, omega: sp.Matrix, domega: sp.Matrix) -> sp.Matrix:
    """Khalil's ``U = S(domega) + S(omega) S(omega)``, so that ``U x = domega x x + omega x (omega x x)``.

    One matrix per link serves every point of it (the next joint's origin and the centre of mass): 6 products
    of the angular velocity instead of two double cross products per point.
    """
    ax, ay, az = domega
    products = _products(prog, omega)
    xx, yy, zz = products[(2, 0, 0)], products[(0, 2, 0)], products[(0, 0, 2)]
    xy, xz, yz = products[(1, 1, 0)], products[(1, 0, 1)], products[(0, 1, 1)]

    def entry(product: sp.Expr, sign: int, acceleration: sp.Expr) -> sp.Expr:
        return cancelling_sum(prog, [product, sign * acceleration])

    return prog.matrix(
        sp.Matrix(
            [
                [-(yy + zz), entry(xy, -1, az), entry(xz, 1, ay)],
                [entry(xy, 1, az), -(xx + zz), entry(yz, -1, ax)],
                [entry(xz, -1, ay), entry(yz, 1, ax), -(xx + yy)],
            ]
        )
    )
