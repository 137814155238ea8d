"""The objectives of a plan: each integrand as ``a sum max(g, 0) + b linear + smooth``, on CasADi or NumPy values.

The transcription bounds every ``g`` by a slack at each Runge-Kutta stage (exact positive parts); the certificate
and the references evaluate the same integrands exactly on NumPy samples (``exact_cost``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

OBJECTIVES = ("effort", "positive-work", "absolute-work", "regen", "bus", "electrical", "time")


def _credit_braking(eta: float) -> tuple[float, float]:
    return 1.0 - eta, eta


# objective -> eta -> (coefficient of the integrated positive part, coefficient of the linear part)
POSITIVE_PART = {
    "effort": lambda eta: (0.0, 0.0),
    "time": lambda eta: (0.0, 0.0),
    "positive-work": lambda eta: (1.0, 0.0),
    "absolute-work": lambda eta: (2.0, -1.0),  # |p| = 2 max(p, 0) - p
    "regen": _credit_braking,
    "bus": _credit_braking,
    "electrical": lambda eta: (1.0, 0.0),
}


def parts(objective: str, tau: Any, dq: Any, motor: Any) -> tuple[Any, Any, Any]:
    """``(g, linear, smooth)``: the integrand is ``a sum max(g, 0) + b linear + smooth`` (see ``POSITIVE_PART``).

    Works on CasADi and NumPy values alike (the joint axis first for CasADi, a column per sample; last for NumPy).
    """
    import casadi as ca

    exact = isinstance(tau, np.ndarray)

    def total(v: Any) -> Any:
        return np.sum(v, axis=-1) if exact else ca.sum1(v)

    p = tau * dq
    if objective == "effort":
        return 0 * total(p), 0 * total(p), total(tau**2)
    if objective == "time":
        return 0 * total(p), 0 * total(p), 0 * total(p)
    if objective == "bus":
        net = total(p)
        return net, net, 0 * net
    if objective == "electrical":
        r, k = motor
        coefficient = np.asarray(r) / np.asarray(k) ** 2
        loss = coefficient * tau**2 if exact else ca.repmat(ca.DM(coefficient), 1, tau.shape[1]) * tau**2
        return p + loss, 0 * total(p), 0 * total(p)
    return p, total(p), 0 * total(p)


def integrand(objective: str, tau: np.ndarray, dq: np.ndarray, eta: float, motor: Any) -> np.ndarray:
    """The exact integrand of ``objective`` at NumPy samples (joint axis last)."""
    a, b = POSITIVE_PART[objective](eta)
    g, lin, smooth = parts(objective, tau, dq, motor)
    pos = np.maximum(g, 0.0)
    return a * (np.sum(pos, axis=-1) if np.ndim(pos) == np.ndim(tau) else pos) + b * lin + smooth


def exact_cost(
    objective: str, t: np.ndarray, tau: np.ndarray, dq: np.ndarray, eta: float = 0.0, motor: Any = None
) -> float:
    """The objective of the samples ``(t, tau, dq)`` with the exact integrand, by the trapezoidal rule."""
    if objective == "time":
        return float(t[-1] - t[0])
    f = integrand(objective, tau, dq, eta, motor)
    return float(np.sum((f[1:] + f[:-1]) / 2 * np.diff(t)))
