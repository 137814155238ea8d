"""``IdentifiedArm``: the dynamics an identification gives, ``tau = Y_base(q, dq, ddq) pi_base``, drives included.

It offers what the planners and the integrators need (``forward_dynamics``, ``inverse_dynamics``, ``gravity``,
``casadi_forward_dynamics``, ``casadi_inverse_dynamics``) for an arm whose parameters are known only as base
parameters: the mass matrix's columns are ``Y_base(q, 0, e_j) pi - G(q)`` and
``ddq = M^-1 (tau - Y_base(q, dq, 0) pi)``. In the CasADi functions the Coulomb friction's ``sign(dq)`` is
smoothed as ``tanh(dq / SMOOTH_VELOCITY)`` (an optimiser cannot cross the jump); the NumPy methods keep the exact
sign.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from twor_sym.arm import SerialArm
from twor_sym.errors import InvalidArgumentError

SMOOTH_VELOCITY = 1e-2  # rad/s (m/s): the width of the Coulomb friction's smoothed sign in the CasADi dynamics


class IdentifiedArm:
    """The dynamics of ``arm``'s structure with the base parameters ``base_parameters`` (shape (r,))."""

    def __init__(self, arm: SerialArm, base_parameters: Any) -> None:
        pi = np.asarray(base_parameters, dtype=float)
        if pi.shape != (len(arm.base_parameter_names),) or not np.isfinite(pi).all():
            raise InvalidArgumentError(f"base_parameters must be {len(arm.base_parameter_names)} finite numbers")
        self.arm = arm
        self.base_parameters = pi
        self.n = arm.n
        self.name = f"{arm.name} (identified)"
        self.joint_limits = arm.joint_limits
        self.joint_types = arm.joint_types
        self._key = (arm, tuple(pi.tolist()))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, IdentifiedArm) and self._key == other._key

    def __hash__(self) -> int:
        return hash(self._key)

    def inverse_dynamics(self, q: Any, dq: Any, ddq: Any) -> np.ndarray:
        """``Y_base(q, dq, ddq) pi_base``, shape (..., n)."""
        return self.arm.base_regressor(q, dq, ddq) @ self.base_parameters

    def gravity(self, q: Any) -> np.ndarray:
        """The torques at rest, shape (..., n)."""
        q = np.asarray(q, dtype=float)
        return self.inverse_dynamics(q, np.zeros_like(q), np.zeros_like(q))

    def mass_matrix(self, q: Any) -> np.ndarray:
        """``M(q)`` (rotor inertia included), shape (..., n, n)."""
        q = np.asarray(q, dtype=float)
        zero = np.zeros_like(q)
        g = self.inverse_dynamics(q, zero, zero)
        eye = np.eye(self.n)
        cols = [self.inverse_dynamics(q, zero, np.broadcast_to(eye[j], q.shape)) - g for j in range(self.n)]
        return np.stack(cols, axis=-1)

    def forward_dynamics(self, q: Any, dq: Any, tau: Any) -> np.ndarray:
        """``ddq = M^-1 (tau - Y_base(q, dq, 0) pi)``, shape (..., n)."""
        q, dq, tau = (np.asarray(v, dtype=float) for v in (q, dq, tau))
        q, dq, tau = np.broadcast_arrays(q, dq, tau)
        h = self.inverse_dynamics(q, dq, np.zeros_like(q))
        return np.linalg.solve(self.mass_matrix(q), (tau - h)[..., None])[..., 0]

    def casadi_inverse_dynamics(self) -> Any:
        """The inverse dynamics as a ``casadi.Function`` ``(q, dq, ddq) -> tau`` (the flat planner's).

        ``Y_base(q, dq, ddq) pi``, the Coulomb friction's ``sign(dq)`` smoothed as ``tanh(dq / SMOOTH_VELOCITY)``
        (an optimiser cannot cross a jump in the dynamics; the difference is the friction torque within a few
        ``SMOOTH_VELOCITY`` of rest).
        """
        import casadi as ca

        yb = self.arm.model.casadi_function("base_regressor")
        params, pi = ca.DM(self.arm.params), ca.DM(self.base_parameters)
        q, dq, ddq = (ca.SX.sym(s, self.n) for s in ("q", "dq", "ddq"))
        tau = ca.mtimes(yb(q, dq, ddq, params), pi)
        names = self.arm.base_parameter_names
        for j in range(self.n):
            if f"Fc{j + 1}" in names:
                fc = float(self.base_parameters[names.index(f"Fc{j + 1}")])
                unit = ca.DM(np.eye(self.n)[j])
                tau = tau + fc * (ca.tanh(dq[j] / SMOOTH_VELOCITY) - ca.sign(dq[j])) * unit
        return ca.Function("inverse_dynamics", [q, dq, ddq], [tau], ["q", "dq", "ddq"], ["tau"])

    def casadi_forward_dynamics(self) -> Any:
        """The forward dynamics as a ``casadi.Function`` ``(q, dq, tau) -> ddq``, from ``casadi_inverse_dynamics``.

        ``M`` by its columns ``ID(q, 0, e_j) - G(q)``, then ``ddq = M^-1 (tau - ID(q, dq, 0))``.
        """
        import casadi as ca

        inverse = self.casadi_inverse_dynamics()
        q, dq, tau = (ca.SX.sym(s, self.n) for s in ("q", "dq", "tau"))
        zero = ca.SX.zeros(self.n)
        g = inverse(q, zero, zero)
        m = ca.horzcat(*[inverse(q, zero, ca.DM(np.eye(self.n)[j])) - g for j in range(self.n)])
        h = inverse(q, dq, zero)
        return ca.Function("forward_dynamics", [q, dq, tau], [ca.solve(m, tau - h)], ["q", "dq", "tau"], ["ddq"])
