"""Energies, the Lagrangian, and the Euler-Lagrange equations of motion.

Convention: ``tau = M(q) ddq + C(q, dq) dq + G(q)``, with ``C`` built from the Christoffel symbols of ``M`` (so
``dM/dt - 2C`` is skew-symmetric). Energies in J, torques in N m (revolute) or N (prismatic).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derive.kinematics import (
    base_T_links,
    com_jacobians,
    com_positions,
    com_velocities,
    simplify_matrix,
    simplify_trig,
)
from derive.model import ArmModel


@cache
def kinetic_energies(arm: ArmModel) -> tuple[sp.Expr, ...]:
    """``K_i = 1/2 m_i |v_ci|^2 + 1/2 omega_i^T (R_i I_i R_i^T) omega_i`` for each link, J."""
    dq = sp.Matrix(arm.dq)
    out = []
    for link, t, jac, v in zip(arm.links, base_T_links(arm), com_jacobians(arm), com_velocities(arm)):
        omega = jac[3:, :] * dq
        rot = t[:3, :3]
        inertia_base = rot * link.inertia * rot.T
        k = sp.Rational(1, 2) * link.mass * (v.T * v)[0, 0] + sp.Rational(1, 2) * (omega.T * inertia_base * omega)[0, 0]
        out.append(simplify_trig(k))
    return tuple(out)


@cache
def potential_energies(arm: ArmModel) -> tuple[sp.Expr, ...]:
    """``V_i = -m_i g . p_ci`` for each link (``m_i g y_ci`` for gravity along -y), zero at the base origin, J."""
    return tuple(
        simplify_trig(-link.mass * (arm.gravity.T * p)[0, 0]) for link, p in zip(arm.links, com_positions(arm))
    )


def kinetic_energy(arm: ArmModel) -> sp.Expr:
    """Total kinetic energy ``K = sum K_i``, J."""
    return simplify_trig(sp.Add(*kinetic_energies(arm)))


def potential_energy(arm: ArmModel) -> sp.Expr:
    """Total potential energy ``V = sum V_i``, J."""
    return simplify_trig(sp.Add(*potential_energies(arm)))


def lagrangian(arm: ArmModel) -> sp.Expr:
    """``L = K - V``, J."""
    return kinetic_energy(arm) - potential_energy(arm)


def time_derivative(expr: sp.Expr, arm: ArmModel) -> sp.Expr:
    """``d/dt expr(q, dq)`` along a motion: ``sum_j d expr/d q_j dq_j + d expr/d dq_j ddq_j``."""
    return sp.Add(
        *[sp.diff(expr, qj) * dqj + sp.diff(expr, dqj) * ddqj for qj, dqj, ddqj in zip(arm.q, arm.dq, arm.ddq)]
    )


@cache
def euler_lagrange_torques(arm: ArmModel) -> sp.ImmutableMatrix:
    """Joint torques ``tau_i = d/dt dL/d dq_i - dL/d q_i``, shape (n, 1), from the Lagrangian directly."""
    lag = lagrangian(arm)
    out = []
    for qi, dqi in zip(arm.q, arm.dq):
        out.append(simplify_trig(time_derivative(sp.diff(lag, dqi), arm) - sp.diff(lag, qi)))
    return sp.ImmutableMatrix(out)


@cache
def inverse_dynamics_partials(arm: ArmModel) -> tuple[sp.Expr, ...]:
    """``d tau / d q`` and ``d tau / d dq`` of the Euler-Lagrange torques, flattened from shape (2, n, n).

    Entry ``[0, i, j]`` is ``d tau_i / d q_j``, entry ``[1, i, j]`` is ``d tau_i / d dq_j`` (``d tau / d ddq`` is
    ``M``); each is differentiated from the closed form and simplified as the torques are.
    """
    tau = euler_lagrange_torques(arm)
    n = arm.n
    return tuple(simplify_trig(sp.diff(tau[i], var[j])) for var in (arm.q, arm.dq) for i in range(n) for j in range(n))


@cache
def mass_matrix(arm: ArmModel) -> sp.ImmutableMatrix:
    """Joint-space inertia ``M(q) = d^2 K / d dq^2``, shape (n, n), symmetric positive definite, kg m^2."""
    k = kinetic_energy(arm)
    n = arm.n
    return sp.ImmutableMatrix(n, n, lambda i, j: simplify_trig(sp.diff(k, arm.dq[i], arm.dq[j])))


@cache
def coriolis_matrix(arm: ArmModel) -> sp.ImmutableMatrix:
    """Coriolis/centrifugal matrix from the Christoffel symbols of ``M``, shape (n, n).

    ``C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) dq_i``.
    """
    m = mass_matrix(arm)
    n = arm.n
    q, dq = arm.q, arm.dq

    def entry(k: int, j: int) -> sp.Expr:
        terms = [
            sp.Rational(1, 2) * (sp.diff(m[k, j], q[i]) + sp.diff(m[k, i], q[j]) - sp.diff(m[i, j], q[k])) * dq[i]
            for i in range(n)
        ]
        return simplify_trig(sp.Add(*terms))

    return sp.ImmutableMatrix(n, n, entry)


@cache
def gravity_vector(arm: ArmModel) -> sp.ImmutableMatrix:
    """Gravity torques ``G(q) = dV/dq``, shape (n, 1), N m."""
    v = potential_energy(arm)
    return sp.ImmutableMatrix([simplify_trig(sp.diff(v, qi)) for qi in arm.q])


@cache
def forward_dynamics(arm: ArmModel) -> sp.ImmutableMatrix:
    """Joint accelerations ``ddq = M^-1 (tau - C dq - G)``, shape (n, 1), rad/s^2.

    Up to three joints the inverse is written with the adjugate over the (simplified) determinant, which
    stays compact; larger arms use SymPy's symbolic LU solve.
    """
    m = mass_matrix(arm)
    rhs = sp.Matrix(arm.tau) - coriolis_matrix(arm) * sp.Matrix(arm.dq) - gravity_vector(arm)
    if arm.n <= 3:
        det = mass_matrix_determinant(arm)
        adj = simplify_matrix(m.adjugate())
        return sp.ImmutableMatrix([sp.Add(*[adj[i, j] * rhs[j] for j in range(arm.n)]) / det for i in range(arm.n)])
    return sp.ImmutableMatrix(m.LUsolve(rhs))


@cache
def forward_dynamics_partials(arm: ArmModel) -> tuple[sp.Expr, ...]:
    """``d ddq / d q``, ``d ddq / d dq`` and ``M^-1`` of the closed-form forward dynamics, from shape (3, n, n).

    ``d FD/d x = -M^-1 d ID/d x`` at ``ddq = FD(q, dq, tau)`` (differentiating ``ID(q, dq, FD) = tau``), with
    ``M^-1`` the adjugate over the determinant up to three joints (as ``forward_dynamics``), SymPy's LU inverse
    beyond.
    """
    n = arm.n
    m = mass_matrix(arm)
    if n <= 3:
        minv = simplify_matrix(m.adjugate()) / mass_matrix_determinant(arm)
    else:
        minv = m.inv(method="LU")
    at = dict(zip(arm.ddq, forward_dynamics(arm)))
    partials = inverse_dynamics_partials(arm)
    out = []
    for block in range(2):
        d = sp.Matrix(n, n, [partials[block * n * n + k].xreplace(at) for k in range(n * n)])
        out += list(-minv * d)
    return (*out, *minv)


@cache
def mass_matrix_determinant(arm: ArmModel) -> sp.Expr:
    """``det M(q)``, simplified."""
    return simplify_trig(mass_matrix(arm).det(method="berkowitz"))


def clear_caches() -> None:
    """Forget every derived quantity, so that the next derivation starts afresh from the model.

    A test that must exercise the derivation itself (and not a result cached by an earlier test in the same
    process, such as the mutation tests' runs) clears these first, with ``newton_euler.clear_caches``.
    """
    for fn in (
        kinetic_energies,
        potential_energies,
        euler_lagrange_torques,
        inverse_dynamics_partials,
        forward_dynamics_partials,
        mass_matrix,
        coriolis_matrix,
        gravity_vector,
        forward_dynamics,
        mass_matrix_determinant,
    ):
        fn.cache_clear()
