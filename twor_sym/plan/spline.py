"""Clamped B-splines of one variable: their knots, their basis and its derivatives, and a Gauss-Legendre grid.

The flat planner writes each joint's motion as ``q(t) = sum_a c_a N_a(t)``, a clamped B-spline of ``degree`` on
``[0, T]`` with ``controls`` control points and uniform interior knots. ``basis`` evaluates ``N_a`` and its first
derivatives at any times by the Cox-de Boor recursion (written here, some thirty lines, because the runtime depends
on NumPy and CasADi only; the tests compare it with SciPy's ``BSpline.design_matrix``).
"""

from __future__ import annotations

import numpy as np

from twor_sym._validate import integer_in

MAX_CONTROLS = 500
MIN_DEGREE, MAX_DEGREE = 3, 9  # q'' continuous at the knots (the torque has no jump) up to where the basis is stiff


def clamped_knots(duration: float, controls: int, degree: int) -> np.ndarray:
    """The knots of a clamped B-spline on ``[0, duration]``: ``degree + 1`` at each end, uniform between."""
    degree = integer_in("degree", degree, MIN_DEGREE, MAX_DEGREE)
    controls = integer_in(
        "controls",
        controls,
        degree + 5,
        MAX_CONTROLS,
        f" for degree {degree} (four control points are set by the boundary states, at least one must be free)",
    )
    inner = np.linspace(0.0, duration, controls - degree + 1)
    return np.concatenate([np.zeros(degree), inner, np.full(degree, float(duration))])


def basis(knots: np.ndarray, degree: int, t: np.ndarray, derivatives: int = 2) -> np.ndarray:
    """The basis functions and their derivatives at ``t``: shape ``(derivatives + 1, len(t), controls)``.

    ``out[d, k, a]`` is the ``d``-th derivative of ``N_a`` at ``t[k]``; at the right end ``t = T`` the basis is
    continued from the last span (the spline's value there is its limit from the left).
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    m = len(knots) - degree - 1
    # the span of each time: knots[j] <= t < knots[j + 1], the last non-empty one at the right end
    last = m - 1
    span = np.clip(np.searchsorted(knots, t, side="right") - 1, degree, last)
    # degree-0 basis on the full knot vector, then Cox-de Boor up to each degree (all kept for the derivatives)
    levels = [np.zeros((len(t), len(knots) - 1))]
    levels[0][np.arange(len(t)), span] = 1.0
    for p in range(1, degree + 1):
        prev = levels[-1]
        count = len(knots) - p - 1
        left_den = knots[p : p + count] - knots[:count]
        right_den = knots[p + 1 : p + 1 + count] - knots[1 : 1 + count]
        with np.errstate(divide="ignore", invalid="ignore"):
            left = np.where(left_den > 0, (t[:, None] - knots[:count]) / left_den, 0.0)
            right = np.where(right_den > 0, (knots[p + 1 : p + 1 + count] - t[:, None]) / right_den, 0.0)
        levels.append(left * prev[:, :count] + right * prev[:, 1 : 1 + count])
    out = np.empty((derivatives + 1, len(t), m))
    for d in range(derivatives + 1):
        out[d] = _derivative(knots, levels, degree, d)[:, :m]
    return out


def _derivative(knots: np.ndarray, levels: list[np.ndarray], p: int, d: int) -> np.ndarray:
    """The ``d``-th derivative of every degree-``p`` basis function.

    ``N_{a,p}' = p N_{a,p-1} / (t_{a+p} - t_a) - p N_{a+1,p-1} / (t_{a+p+1} - t_{a+1})``, applied ``d`` times.
    """
    if d == 0:
        return levels[p]
    lower = _derivative(knots, levels, p - 1, d - 1)
    count = len(knots) - p - 1
    den_a = knots[p : p + count] - knots[:count]
    den_b = knots[p + 1 : p + 1 + count] - knots[1 : 1 + count]
    with np.errstate(divide="ignore"):
        a = np.where(den_a > 0, p / np.where(den_a > 0, den_a, 1.0), 0.0)
        b = np.where(den_b > 0, p / np.where(den_b > 0, den_b, 1.0), 0.0)
    return a * lower[:, :count] - b * lower[:, 1 : 1 + count]


def gauss_legendre(knots: np.ndarray, points: int) -> tuple[np.ndarray, np.ndarray]:
    """Times and weights of ``points``-point Gauss-Legendre quadrature on every non-empty span of ``knots``.

    Exact for polynomials of degree ``2 points - 1`` on each span. The nodes and weights by Golub and Welsch (the
    eigenvalues of the Jacobi matrix of the Legendre polynomials, and the squared first components of its
    eigenvectors): ``numpy.polynomial.legendre.leggauss`` gives the same, but importing ``numpy.polynomial`` costs
    more than a plan (some 40 ms).
    """
    k = np.arange(1, points)
    off = k / np.sqrt(4.0 * k * k - 1.0)
    x, vectors = np.linalg.eigh(np.diag(off, 1) + np.diag(off, -1))
    w = 2.0 * vectors[0] ** 2
    spans = knots[np.r_[True, np.diff(knots) > 0]]  # the distinct knots, in order
    a, b = spans[:-1, None], spans[1:, None]
    return ((a + b) / 2 + (b - a) / 2 * x).ravel(), ((b - a) / 2 * w).ravel()


def boundary_maps(knots: np.ndarray, degree: int) -> tuple[np.ndarray, np.ndarray]:
    """``(free_map, fixed_map)``: the control points ``c = free_map z + fixed_map (q0, dq0, qf, dqf)``.

    The first two and last two control points are fixed by the values and first derivatives at the two ends (a
    clamped spline's ends depend on those alone); ``z`` are the others, in order. Shapes (m, m - 4) and (m, 4).
    """
    m = len(knots) - degree - 1
    ends = basis(knots, degree, np.array([knots[0], knots[-1]]), derivatives=1)
    e = np.stack([ends[0, 0], ends[1, 0], ends[0, 1], ends[1, 1]])  # E c = (q0, dq0, qf, dqf)
    fixed_idx, free_idx = np.array([0, 1, m - 2, m - 1]), np.arange(2, m - 2)
    solve = np.linalg.inv(e[:, fixed_idx])
    free_map = np.zeros((m, m - 4))
    free_map[free_idx, np.arange(m - 4)] = 1.0
    free_map[fixed_idx] = -solve @ e[:, free_idx]
    fixed_map = np.zeros((m, 4))
    fixed_map[fixed_idx] = solve
    return free_map, fixed_map


def derivative_controls(knots: np.ndarray, degree: int) -> np.ndarray:
    """``D`` (m - 1, m): the control points of the derivative's spline, ``p (c_{a+1} - c_a) / (t_{a+p+1} - t_{a+1})``.

    By the convex-hull property the derivative lies between the smallest and the largest of them at every instant.
    """
    m = len(knots) - degree - 1
    diff = np.zeros((m - 1, m))
    scale = degree / (knots[degree + 1 : degree + m] - knots[1:m])
    diff[np.arange(m - 1), np.arange(m - 1)] = -scale
    diff[np.arange(m - 1), np.arange(1, m)] = scale
    return diff
