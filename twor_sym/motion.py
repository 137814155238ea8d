"""Joint trajectories: polynomials in time, the paper's motions, and quintic rest-to-rest moves.

The paper gives its joint trajectories in degrees (Section 5.1 and the Appendix); they are stored here as
coefficients in degrees exactly as printed and converted to radians once, in ``JointPolynomials.from_degrees``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from twor_sym._validate import as_array
from twor_sym.errors import InvalidArgumentError


@dataclass(frozen=True)
class JointPolynomials:
    """``q_j(t) = sum_k coeffs[j, k] t^k`` (rad, or m for a prismatic joint) for ``0 <= t <= duration`` (s).

    coeffs : ndarray, shape (n, K), one row per joint (n >= 1), ascending powers of t, rad / s^k (m / s^k)
    """

    coeffs: np.ndarray
    duration: float
    label: str = ""

    def __post_init__(self) -> None:
        c = as_array("coeffs", self.coeffs, None)
        if c.ndim != 2 or c.shape[0] < 1 or c.shape[1] < 1:
            raise InvalidArgumentError(
                f"coeffs must have shape (n, K) with n, K >= 1 (one row per joint), got {c.shape}"
            )
        if not np.isfinite(self.duration) or self.duration <= 0:
            raise InvalidArgumentError(f"duration = {self.duration} must be a finite number > 0 s")
        object.__setattr__(self, "coeffs", c)

    @classmethod
    def from_degrees(cls, coeffs_deg: Any, duration: float = 1.0, label: str = "") -> JointPolynomials:
        """From coefficients in degrees (deg / s^k), as the paper prints them."""
        return cls(np.radians(as_array("coeffs_deg", coeffs_deg, None)), float(duration), label)

    @property
    def n(self) -> int:
        """The number of joints."""
        return int(self.coeffs.shape[0])

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, dq, ddq)`` at the times ``t`` (shape (N,)), each shape (N, n), in rad, rad/s, rad/s^2."""
        times = as_array("t", t, None)
        powers = np.arange(self.coeffs.shape[1])
        c = self.coeffs
        n = self.n
        q = np.polynomial.polynomial.polyval(times, c.T).T
        dc = (c * powers)[:, 1:] if c.shape[1] > 1 else np.zeros((n, 1))
        dq = np.polynomial.polynomial.polyval(times, dc.T).T
        ddc = (dc * np.arange(dc.shape[1]))[:, 1:] if dc.shape[1] > 1 else np.zeros((n, 1))
        ddq = np.polynomial.polynomial.polyval(times, ddc.T).T
        shape = (*times.shape, n)
        return np.broadcast_to(q, shape).copy(), np.broadcast_to(dq, shape).copy(), np.broadcast_to(ddq, shape).copy()

    def describe(self) -> list[str]:
        """Each joint's polynomial as text, in degrees (as the paper writes them)."""
        out = []
        for j, row in enumerate(np.degrees(self.coeffs), start=1):
            terms = [
                f"{c:+.6g} t^{k}" if k > 1 else (f"{c:+.6g} t" if k == 1 else f"{c:+.6g}")
                for k, c in enumerate(row)
                if c != 0
            ]
            out.append(f"theta{j}(t) = ({' '.join(terms) or '0'}) deg")
        return out


def quintic_rest_to_rest(q_start: Any, q_end: Any, duration: float, label: str = "") -> JointPolynomials:
    """The minimum-jerk quintic from ``q_start`` to ``q_end`` (rad, or m) in ``duration`` s, at rest at both ends.

    ``q(t) = q0 + (q1 - q0) (10 s^3 - 15 s^4 + 6 s^5)`` with ``s = t / duration``; any number of joints, the
    same in both.
    """
    q0, q1 = as_array("q_start", q_start, None), as_array("q_end", q_end, None)
    if q0.ndim != 1 or q0.size < 1 or q1.shape != q0.shape:
        raise InvalidArgumentError(
            f"q_start and q_end must be two vectors of the same length, one value per joint; got shapes {q0.shape} "
            f"and {q1.shape}"
        )
    if not np.isfinite(duration) or duration <= 0:
        raise InvalidArgumentError(f"duration = {duration} must be a finite number > 0 s")
    d = q1 - q0
    scale = np.array([0, 0, 0, 10 / duration**3, -15 / duration**4, 6 / duration**5])
    coeffs = d[:, None] * scale[None, :]
    coeffs[:, 0] = q0
    return JointPolynomials(coeffs, float(duration), label)


# The paper's trajectories, coefficients in degrees (ascending powers of t), duration 1 s.
PAPER_TRAJECTORIES_DEG: dict[str, dict[str, list[list[float]]]] = {
    # Section 5.1: theta1 = 10t^4 + 10t^3 + 10t^2, theta2 = 50t^4 + 10t^3 (elbow down);
    #              theta1 = 60t^4 + 20t^3 + 10t^2, theta2 = -50t^4 - 10t^3 (elbow up).
    "section_5_1": {
        "elbow_down": [[0, 0, 10, 10, 10], [0, 0, 0, 10, 50]],
        "elbow_up": [[0, 0, 10, 20, 60], [0, 0, 0, -10, -50]],
    },
    # Appendix: theta1 = 180t - 20t^2 - 70t^5, theta2 = -180t + 20t^2 + 100t^5 (elbow up);
    #           theta1 = 90t^10 - 60t^2, theta2 = -90t^10 + 150t^2 (elbow down).
    "appendix": {
        "elbow_down": [[0, 0, -60, 0, 0, 0, 0, 0, 0, 0, 90], [0, 0, 150, 0, 0, 0, 0, 0, 0, 0, -90]],
        "elbow_up": [[0, 180, -20, 0, 0, -70], [0, -180, 20, 0, 0, 100]],
    },
}


def paper_trajectory(study: str, posture: str) -> JointPolynomials:
    """One of the paper's trajectories: ``study`` "section_5_1" or "appendix", ``posture`` "elbow_up"/"elbow_down"."""
    if study not in PAPER_TRAJECTORIES_DEG:
        raise InvalidArgumentError(f"unknown study {study!r}; allowed: {', '.join(PAPER_TRAJECTORIES_DEG)}")
    if posture not in ("elbow_up", "elbow_down"):
        raise InvalidArgumentError(f"unknown posture {posture!r}; allowed: 'elbow_up', 'elbow_down'")
    return JointPolynomials.from_degrees(PAPER_TRAJECTORIES_DEG[study][posture], 1.0, f"{study} {posture}")
