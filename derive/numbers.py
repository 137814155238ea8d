"""The numbers a robot description holds, checked the same way whichever file format they come from.

A description file (TOML) and a URDF both give lengths, masses, inertias and angles as floats; both readers call
these checks so that a number refused in one is refused, with the same words, in the other.
"""

from __future__ import annotations

import math

import sympy as sp

MAGNITUDES = (1e-12, 1e6)  # the supported |value| of a nonzero number, SI units


def number_problem(value: float) -> str | None:
    """Why ``value`` cannot be a number of a robot description, or ``None`` when it can."""
    if not math.isfinite(value):
        return f"{value} is not finite; every number must be finite"
    lo, hi = MAGNITUDES
    if value != 0 and not lo <= abs(value) <= hi:
        return f"|{value}| is outside the supported magnitudes {lo:g} to {hi:g} (SI units)"
    return None


def constant(value: float) -> sp.Expr:
    """A plain number: an exact integer when it is one (so zeros and ones fold away), else the float itself."""
    return sp.Integer(int(value)) if value.is_integer() else sp.Float(value)


def inertia_problem(tensor: sp.MatrixBase, triangle: bool) -> str | None:
    """Why a numeric 3x3 inertia tensor (kg m^2) is not a body's, or ``None``.

    It must be positive semi-definite and, when ``triangle``, satisfy the triangle inequalities of its principal
    moments (a physical body's); a tensor with parameters in it is left to the runtime, which has their values.
    """
    if tensor.free_symbols:
        return None
    import numpy as np  # the derivation side uses NumPy for this one numeric check

    m = np.array(tensor.tolist(), dtype=float)
    eig = np.linalg.eigvalsh(m)
    tol = 1e-12 * max(1.0, float(np.abs(m).max()))
    if eig.min() < -tol:
        return f"is not positive semi-definite (eigenvalues {eig.tolist()}); kg m^2"
    a, b, c = sorted(eig)
    if triangle and c > a + b + tol:
        return (
            f"violates the triangle inequality (principal moments {a:.6g}, {b:.6g}, {c:.6g}: the largest must not "
            "exceed the sum of the other two)"
        )
    return None
