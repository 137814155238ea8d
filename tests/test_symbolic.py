"""The derivation checked symbolically: against the paper's printed equations and against itself."""

import random

import sympy as sp
from reference import paper_torques

from derive import dynamics, kinematics
from derive.model import planar_2r, planar_3r


def _point_mass(arm):
    """Substitutions that make the paper's model: centres of mass at the link ends, no rotational inertia."""
    names = {str(p): p for p in arm.params}
    return {names["lc1"]: names["l1"], names["lc2"]: names["l2"], names["I1"]: 0, names["I2"]: 0}


def _zero(expr) -> bool:
    """Exactly zero, by expanding every sine and cosine of a sum into products (SymPy's expand_trig)."""
    return sp.expand(sp.expand_trig(sp.expand(expr))) == 0


def _zero_at_random_points(expr, points: int = 4) -> bool:
    """Zero at random rational points, evaluated to 60 digits: an analytic expression that is not identically
    zero vanishes at such points with probability zero. Used where exact expansion is too slow (the 3-R)."""
    rng = random.Random(1234)
    symbols = sorted(expr.free_symbols, key=str)
    for _ in range(points):
        values = {s: sp.Rational(rng.randint(1, 10**6), 10**6) * 3 for s in symbols}
        if abs(sp.N(expr.xreplace(values), 60)) > sp.Float("1e-40"):
            return False
    return True


def test_transform_equals_paper_equation_3():
    arm = planar_2r()
    q1, q2 = arm.q
    l1, l2 = arm.params[:2]
    c1, s1, c12, s12 = sp.cos(q1), sp.sin(q1), sp.cos(q1 + q2), sp.sin(q1 + q2)
    paper = sp.Matrix(
        [[c12, -s12, 0, l1 * c1 + l2 * c12], [s12, c12, 0, l1 * s1 + l2 * s12], [0, 0, 1, 0], [0, 0, 0, 1]]
    )
    assert all(_zero(e) for e in kinematics.base_T_links(arm)[-1] - paper)


def test_torques_equal_paper_28_29_for_point_masses():
    arm = planar_2r()
    l1, l2, m1, m2 = arm.params[:4]
    g = arm.params[-1]
    tau1, tau2 = paper_torques(l1, l2, m1, m2, g, arm.q, arm.dq, arm.ddq, cos=sp.cos, sin=sp.sin)
    derived = dynamics.euler_lagrange_torques(arm).subs(_point_mass(arm))
    assert _zero(derived[0] - tau1)
    assert _zero(derived[1] - tau2)


def test_kinetic_and_potential_energy_equal_paper_section_4():
    arm = planar_2r()
    q1, q2 = arm.q
    d1, d2 = arm.dq
    l1, l2, m1, m2 = arm.params[:4]
    g = arm.params[-1]
    k1 = m1 * l1**2 * d1**2 / 2
    k2 = m2 * l1**2 * d1**2 / 2 + m2 * l2**2 * (d1 + d2) ** 2 / 2 + m2 * l1 * l2 * (d1**2 + d1 * d2) * sp.cos(q2)
    v1 = m1 * g * l1 * sp.sin(q1)
    v2 = m2 * g * (l1 * sp.sin(q1) + l2 * sp.sin(q1 + q2))
    subs = _point_mass(arm)
    ks = [k.subs(subs) for k in dynamics.kinetic_energies(arm)]
    vs = [v.subs(subs) for v in dynamics.potential_energies(arm)]
    assert _zero(ks[0] - k1) and _zero(ks[1] - k2)
    assert _zero(vs[0] - v1) and _zero(vs[1] - v2)


def _identities(arm, zero):
    m = dynamics.mass_matrix(arm)
    c = dynamics.coriolis_matrix(arm)
    g = dynamics.gravity_vector(arm)
    ddq, dq = sp.Matrix(arm.ddq), sp.Matrix(arm.dq)
    tau = dynamics.euler_lagrange_torques(arm)
    assert all(zero(e) for e in tau - (m * ddq + c * dq + g)), "tau != M ddq + C dq + G"
    assert all(zero(e) for e in m - m.T), "M not symmetric"
    mdot = sp.Matrix(arm.n, arm.n, lambda i, j: dynamics.time_derivative(m[i, j], arm))
    skew = mdot - 2 * c
    assert all(zero(e) for e in skew + skew.T), "dM/dt - 2C not skew-symmetric"
    # Power balance: d(K + V)/dt = tau . dq
    energy = dynamics.kinetic_energy(arm) + dynamics.potential_energy(arm)
    assert zero(dynamics.time_derivative(energy, arm) - (tau.T * dq)[0, 0])
    # forward dynamics inverts inverse dynamics: M(q) fd(q, dq, tau) = tau - C dq - G (a rational identity)
    residual = m * dynamics.forward_dynamics(arm) - (sp.Matrix(arm.tau) - c * dq - g)
    assert all(_zero_at_random_points(e) for e in residual)


def test_2r_identities_hold_symbolically():
    _identities(planar_2r(), _zero)


def test_3r_derives_and_identities_hold_with_no_code_change():
    arm = planar_3r()
    assert arm.n == 3
    _identities(arm, _zero_at_random_points)


def test_the_printers_write_small_inverse_powers_as_divisions():
    """x**-k (k = 2..4) is a division by a power in NumPy and CasADi, and by a product in C; the base is
    parenthesised when it is a sum (1/(a + b)**3 is not 1/a + b**3)."""
    from derive.printers import CasadiPrinter, CPrinter, NumpyPrinter

    a, b = sp.symbols("a b", real=True)
    for printer in (NumpyPrinter(), CasadiPrinter()):
        assert printer.doprint(a**-2) == "1/a**2"
        assert printer.doprint((a + b) ** -3) == "1/(a + b)**3"
    assert CPrinter().doprint((a + b) ** -3) == "1.0/((a + b)*(a + b)*(a + b))"
    assert CPrinter().doprint(a**4) == "(a*a*a*a)"
    assert CasadiPrinter().doprint(sp.sqrt(a + b)) == "ca.sqrt(a + b)"
