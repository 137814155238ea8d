"""What a plan's boundary states and limits may be: checked once, before a transcription is built or solved."""

from __future__ import annotations

from typing import Any

import numpy as np

from twor_sym.errors import InvalidArgumentError


def as_state(name: str, value: Any, n: int) -> np.ndarray:
    """A boundary state: ``n`` finite numbers, else a clear error."""
    v = np.asarray(value, dtype=float)
    if v.shape != (n,) or not np.isfinite(v).all():
        raise InvalidArgumentError(f"{name} must be {n} finite numbers, got {np.asarray(value).tolist()!r}")
    return v


def within_joint_limits(name: str, q: np.ndarray, limits: Any) -> None:
    """Refuse a boundary configuration outside the arm's joint limits (no motion could start or end there)."""
    for i, (value, (lo, hi)) in enumerate(zip(q, limits)):
        if not lo <= value <= hi:
            raise InvalidArgumentError(
                f"{name}[{i}] = {value!r} is outside joint {i + 1}'s limits [{lo!r}, {hi!r}] (rad, or m if prismatic)"
            )


def boundary_states(
    arm: Any, q0: Any, qf: Any, dq0: Any, dqf: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(q0, qf, dq0, dqf)``, checked: ``n`` finite numbers each, the configurations within the joint limits.

    The velocities are zero (at rest) when not given.
    """
    n = arm.n
    q0, qf = as_state("q0", q0, n), as_state("qf", qf, n)
    within_joint_limits("q0", q0, arm.joint_limits)
    within_joint_limits("qf", qf, arm.joint_limits)
    dq0 = np.zeros(n) if dq0 is None else as_state("dq0", dq0, n)
    dqf = np.zeros(n) if dqf is None else as_state("dqf", dqf, n)
    return q0, qf, dq0, dqf


def tightened(low: np.ndarray, high: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds moved inward by ``margin`` of their magnitude (at least ``margin``); an infinite one stays so.

    A solver that meets a bound only to its tolerance (IPOPT relaxes each by 1e-8 of it) then stays inside the
    arm's own limit.
    """
    with np.errstate(invalid="ignore"):
        low = np.where(np.isfinite(low), low + margin * np.maximum(1.0, np.abs(low)), low)
        high = np.where(np.isfinite(high), high - margin * np.maximum(1.0, np.abs(high)), high)
    return low, high


def joint_bounds(arm: Any, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The arm's joint limits (lower, upper per joint), ``tightened`` by ``margin``."""
    low, high = (np.array(v, dtype=float) for v in zip(*arm.joint_limits))
    return tightened(low, high, margin)


def per_joint_limit(name: str, value: Any, n: int) -> np.ndarray | None:
    """A positive limit per joint (``inf``: no limit on that joint); ``None`` when there is none on any joint."""
    if value is None:
        return None
    try:
        v = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise InvalidArgumentError(f"{name} must be one positive number or {n} of them, got {value!r}") from None
    if np.isnan(v).any() or not (v > 0).all():
        raise InvalidArgumentError(f"{name} must be positive (inf: no limit on that joint), one value or {n}")
    return None if np.isinf(v).all() else v


def arm_limits(arm: Any, kind: str) -> np.ndarray | None:
    """The arm's own ``effort_limits`` or ``velocity_limits`` (from its description), or ``None`` without any."""
    values = getattr(arm, kind, None)
    if values is None:
        return None
    v = np.asarray(values, dtype=float)
    return None if np.isinf(v).all() else v
