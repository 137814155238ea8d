"""Closed-form inverse kinematics of the planar 2-R arm, both elbow branches, written with ``atan2``.

The paper's equations (19)-(21) use ``atan`` of a quotient, which loses the quadrant: at its own target
(0.86, 1.5) with elbow up, the denominator of (21), ``px (l1 + l2 c2) - py l2 s2``, is about -0.009 and
``atan`` returns about -89.8 deg instead of the correct 90.2 deg; and ``theta2 = +-atan(s2/c2)`` is wrong
whenever ``c2 < 0`` (an elbow bent past 90 deg). Here every angle is an ``atan2`` of a numerator and a
denominator that keep their signs.

Branch names follow the paper (Section 5.1): elbow "down" is ``theta2 >= 0``, elbow "up" is ``theta2 <= 0``.

With ``r^2 = x^2 + y^2``, ``k = r^2 - l1^2 - l2^2 = 2 l1 l2 cos(theta2)`` and
``s = sqrt(((l1 + l2)^2 - r^2) (r^2 - (l1 - l2)^2)) = 2 l1 l2 |sin(theta2)|`` (the product form stays accurate
near both reach boundaries; it is clamped at zero so a target on a boundary, such as the home position (2, 0),
solves exactly instead of giving NaN):

* ``theta2 = sigma atan2(s, k)`` with ``sigma = +1`` (down) or ``-1`` (up);
* ``theta1 = atan2((2 l1^2 + k) y - sigma s x, (2 l1^2 + k) x + sigma s y)``, the paper's Cramer's-rule
  solution (17)-(18) multiplied through by ``2 l1 (x^2 + y^2) > 0``.

Reachability (``|l1 - l2| <= r <= l1 + l2``) is checked by the runtime, which owns the error message.
"""

from __future__ import annotations

import sympy as sp

from derive.model import ArmModel
from twor_sym.errors import InvalidArgumentError

ELBOW_SIGN = {"up": -1, "down": 1}
# A target this close to a reach boundary, relative to l1 + l2, is taken as on it and solved exactly.
REACH_TOLERANCE = 1e-12


def ik_target_symbols() -> tuple[sp.Symbol, sp.Symbol]:
    """The end-effector target ``(x, y)`` in the base frame, m."""
    return sp.Symbol("x", real=True), sp.Symbol("y", real=True)


def ik_intermediates(arm: ArmModel) -> tuple[tuple[sp.Symbol, sp.Expr], ...]:
    """The intermediate quantities of the 2-R inverse kinematics, as (symbol, definition) pairs in order.

    ``(k, r^2 - l1^2 - l2^2)`` and ``(s, sqrt(max(0, ((l1 + l2)^2 - r^2)(r^2 - (l1 - l2)^2))))``.
    """
    if not arm.closed_form_ik or arm.n != 2:
        raise InvalidArgumentError(f"invalid model: closed-form IK is for the planar 2-R arm, not {arm.name}")
    x, y = ik_target_symbols()
    l1, l2 = arm.dh_rows[0].a, arm.dh_rows[1].a
    r2 = x**2 + y**2
    k, s = sp.Symbol("k", real=True), sp.Symbol("s", nonnegative=True)
    return (
        (k, r2 - l1**2 - l2**2),
        (s, sp.sqrt(sp.Max(0, ((l1 + l2) ** 2 - r2) * (r2 - (l1 - l2) ** 2)))),
    )


def inverse_kinematics_2r_in_intermediates(arm: ArmModel, elbow: str) -> sp.ImmutableMatrix:
    """``(theta1, theta2)`` written with the intermediates ``k`` and ``s`` of ``ik_intermediates``, shape (2, 1)."""
    if elbow not in ELBOW_SIGN:
        raise InvalidArgumentError(f"unknown elbow {elbow!r}; allowed: 'up', 'down'")
    sigma = ELBOW_SIGN[elbow]
    (k, _), (s, _) = ik_intermediates(arm)
    x, y = ik_target_symbols()
    l1 = arm.dh_rows[0].a
    w = 2 * l1**2 + k
    return sp.ImmutableMatrix([sp.atan2(w * y - sigma * s * x, w * x + sigma * s * y), sigma * sp.atan2(s, k)])


def inverse_kinematics_2r(arm: ArmModel, elbow: str) -> sp.ImmutableMatrix:
    """Joint angles ``(theta1, theta2)`` reaching the target ``(x, y)``, shape (2, 1), rad.

    ``elbow`` is "up" (theta2 <= 0) or "down" (theta2 >= 0). Angles are in (-pi, pi].
    """
    solution = inverse_kinematics_2r_in_intermediates(arm, elbow)
    return sp.ImmutableMatrix(solution.xreplace(dict(reversed(ik_intermediates(arm)))))


def reach_margin(arm: ArmModel) -> sp.Expr:
    """How far inside the reachable annulus the target is, m, plus the tolerance: ``>= 0`` exactly when reachable.

    ``min(r - |l1 - l2|, l1 + l2 - r) + REACH_TOLERANCE (l1 + l2)`` with ``r = sqrt(x^2 + y^2)``.
    """
    if not arm.closed_form_ik or arm.n != 2:
        raise InvalidArgumentError(f"invalid model: closed-form IK is for the planar 2-R arm, not {arm.name}")
    x, y = ik_target_symbols()
    l1, l2 = arm.dh_rows[0].a, arm.dh_rows[1].a
    r = sp.sqrt(x**2 + y**2)
    return sp.Min(r - sp.Abs(l1 - l2), l1 + l2 - r) + sp.Float(REACH_TOLERANCE) * (l1 + l2)
