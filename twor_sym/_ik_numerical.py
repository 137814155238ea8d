"""Numerical inverse kinematics: damped least squares on an arm's generated pose and Jacobian (``ik_numerical``)."""

from __future__ import annotations

from typing import Any

import numpy as np


def damped_least_squares(
    model: Any,
    params: np.ndarray,
    goal: np.ndarray,
    q: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    tol: float,
    max_iter: int,
) -> tuple[np.ndarray, float]:
    """Damped least-squares iterations from ``q`` on ``model``'s generated pose and Jacobian.

    ``goal`` is a position, or a 4x4 pose whose orientation error is ``rotation_error``; every iterate is clipped
    to ``[lo, hi]``. Returns the last iterate and its error (m, and rad for the orientation).
    """
    numpy = model.numpy
    orient = goal.shape == (4, 4)
    damping = 1e-2
    q = q.copy()
    err = np.inf
    for _ in range(max_iter):
        t = numpy.pose(q, params)
        if model.planar:
            e = goal - t[:2, 3]
            jac = numpy.jacobian(q, params)
        else:
            e = (goal[:3, 3] if orient else goal) - t[:3, 3]
            jac = numpy.jacobian(q, params)
            if orient:
                e = np.concatenate([e, rotation_error(goal[:3, :3], t[:3, :3])])
            else:
                jac = jac[:3]
        err = float(np.abs(e).max())
        if err <= tol:
            break
        lam = damping * min(1.0, err)
        step = jac.T @ np.linalg.solve(jac @ jac.T + lam**2 * np.eye(len(e)), e)
        q = np.clip(q + step, lo, hi)
    return q, err


def rotation_error(goal: np.ndarray, current: np.ndarray) -> np.ndarray:
    """The rotation vector (axis times angle, rad, base frame) taking ``current`` to ``goal``.

    The angle is ``atan2(sin, cos)`` of the relative rotation (well conditioned at every angle, where ``arccos``
    of the trace loses half the digits near a half turn). Within 1e-6 rad of a half turn the axis comes from the
    symmetric part of the rotation, and its sign from the antisymmetric part.
    """
    r = goal @ current.T
    twice_sin_axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    sin = float(np.linalg.norm(twice_sin_axis)) / 2
    cos = (float(np.trace(r)) - 1) / 2
    angle = float(np.arctan2(sin, cos))
    if cos < 0 and sin < 1e-6:  # near a half turn
        _, vectors = np.linalg.eigh((r + r.T) / 2)
        axis = vectors[:, -1]
        return angle * (-axis if axis @ twice_sin_axis < 0 else axis)
    if sin < 1e-12:  # no rotation to the digits held: sin(angle) = angle
        return twice_sin_axis / 2
    return angle * twice_sin_axis / (2 * sin)
