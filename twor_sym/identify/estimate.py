"""Estimates of the inertial parameters from stacked observations ``W pi = y``.

* ``least_squares``: ordinary least squares on the base regressor, with the parameters' standard deviations
  from the residual variance, ``cov = s^2 (W^T W)^-1``, ``s^2 = |y - W pi|^2 / (m - r)``.
* ``weighted_least_squares``: Gautier's two-step estimate: the rows of each joint weighted by the inverse of
  that joint's residual standard deviation from the ordinary estimate (joints differ in torque scale and noise).
* ``physically_consistent``: the standard parameters of every link (not only the base set), with each link's
  pseudo-inertia ``[[tr(J)/2 E - J, h], [h^T, m]]`` positive semidefinite (Wensing, Kim and Slotine 2017): its
  mass nonnegative, its inertia about the centre of mass positive semidefinite and satisfying the triangle
  inequalities, all as one linear matrix inequality per link, and each drive's rotor inertia and friction
  nonnegative; a semidefinite program for cvxpy with Clarabel
  (the ``identify`` extra). The data fix only the base parameters; a small pull towards a prior (default
  zero) picks the rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from twor_sym.errors import ConvergenceError

PER_LINK = 13  # parameters per link: ten inertial, three of the joint's drive


@dataclass(frozen=True)
class Estimate:
    """Estimated parameters and what the data say about them."""

    method: str
    names: tuple[str, ...]
    values: np.ndarray
    std: np.ndarray  # standard deviations (NaN where the method gives none)
    residual_rms: np.ndarray  # per joint, N m (N)
    condition: float  # of the (weighted) observation matrix

    @property
    def relative_std(self) -> np.ndarray:
        """``std / |value|`` (inf for a value of zero)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.values != 0, self.std / np.abs(self.values), np.inf)


def _check(w: np.ndarray, y: np.ndarray, n: int) -> None:
    if w.ndim != 2 or y.shape != (w.shape[0],):
        raise ValueError(f"W must be (m, p) and y (m,), got {w.shape} and {y.shape}")
    if w.shape[0] % n:
        raise ValueError(f"the rows of W must be whole samples of {n} joints, got {w.shape[0]}")
    if w.shape[0] <= w.shape[1]:
        raise ValueError(f"{w.shape[0]} equations for {w.shape[1]} parameters: record more samples")
    if not (np.isfinite(w).all() and np.isfinite(y).all()):
        raise ValueError("the observations hold NaN or infinity")


def _per_joint_rms(residual: np.ndarray, n: int) -> np.ndarray:
    return np.sqrt(np.mean(residual.reshape(-1, n) ** 2, axis=0))


def _solve(w: np.ndarray, y: np.ndarray, names: tuple[str, ...], n: int, method: str, scale: np.ndarray) -> Estimate:
    """Least squares on rows scaled by ``scale`` (per row), with the covariance of the scaled problem."""
    ws, ys = w * scale[:, None], y * scale
    values, _, rank, sv = np.linalg.lstsq(ws, ys, rcond=None)
    if rank < w.shape[1]:
        raise ValueError(
            f"the observations determine only {rank} of {w.shape[1]} parameters: the motion does not excite them; "
            "use an exciting trajectory (twor_sym.identify.optimise_excitation)"
        )
    residual = ys - ws @ values
    dof = ws.shape[0] - ws.shape[1]
    s2 = float(residual @ residual) / dof
    cov = s2 * np.linalg.inv(ws.T @ ws)
    return Estimate(
        method,
        names,
        values,
        np.sqrt(np.clip(np.diag(cov), 0.0, None)),
        _per_joint_rms(y - w @ values, n),
        float(sv[0] / sv[-1]),
    )


def least_squares(w: np.ndarray, y: np.ndarray, names: tuple[str, ...], n: int) -> Estimate:
    """Ordinary least squares ``min |W pi - y|``: ``W`` (m, r) stacks samples of ``n`` joints, ``y`` (m,)."""
    _check(w, y, n)
    return _solve(w, y, names, n, "ordinary least squares", np.ones(w.shape[0]))


def weighted_least_squares(w: np.ndarray, y: np.ndarray, names: tuple[str, ...], n: int) -> Estimate:
    """Gautier's weighted least squares: each joint's rows divided by its residual deviation from OLS."""
    first = least_squares(w, y, names, n)
    sigma = np.maximum(first.residual_rms, 1e-12 * max(1.0, float(np.abs(y).max())))
    return _solve(w, y, names, n, "weighted least squares", np.tile(1.0 / sigma, w.shape[0] // n))


def pseudo_inertia(link: np.ndarray) -> np.ndarray:
    """The 4 x 4 pseudo-inertia of one link's parameters (XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M, and the drive's)."""
    xx, xy, xz, yy, yz, zz, mx, my, mz, m = link[:10]
    j = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    sigma = np.trace(j) / 2 * np.eye(3) - j
    h = np.array([mx, my, mz])
    return np.block([[sigma, h[:, None]], [h[None, :], np.array([[m]])]])


def physically_consistent(
    w_full: np.ndarray,
    y: np.ndarray,
    names: tuple[str, ...],
    n: int,
    *,
    weights: np.ndarray | None = None,
    prior: np.ndarray | None = None,
    regularisation: float = 1e-6,
) -> Estimate:
    """Standard parameters of every link with each pseudo-inertia positive semidefinite (see the module doc).

    ``w_full`` (m, 13 n) stacks the full regressor (per link the ten inertial parameters and the drive's Ia, Fv,
    Fc, which are constrained nonnegative); ``weights`` (n,) divides each joint's rows (default: none); the
    objective is ``|W pi - y|^2 + regularisation |A|^2 |D (pi - prior)|^2``, with ``D`` the norms of W's columns
    and ``|A|`` the largest singular value of ``W D^-1``: a pull that is small on every column's scale.
    """
    try:
        import cvxpy as cp
    except ImportError as exc:
        raise ImportError("the physically consistent estimate needs cvxpy: pip install 'twor-sym[identify]'") from exc
    _check(w_full, y, n)
    if w_full.shape[1] != PER_LINK * n:
        raise ValueError(f"W must have the 13 n = {PER_LINK * n} columns of the full regressor, got {w_full.shape[1]}")
    rows = w_full.shape[0] // n
    scale = np.ones(w_full.shape[0]) if weights is None else np.tile(1.0 / np.asarray(weights, dtype=float), rows)
    ws, ys = w_full * scale[:, None], y * scale
    p = w_full.shape[1]
    prior = np.zeros(p) if prior is None else np.asarray(prior, dtype=float)
    # Solve for z = |column| * pi: the columns of W differ by orders of magnitude, the scaled ones do not.
    norm = np.linalg.norm(ws, axis=0)
    norm = np.where(norm > 0, norm, 1.0)
    a = ws / norm
    top = float(np.linalg.svd(a, compute_uv=False)[0])
    z = cp.Variable(p)
    pi = cp.multiply(1.0 / norm, z)
    # |A z - y|^2 = |R z - Q^T y|^2 + const with A = QR: the program holds p rows, not one per sample.
    qmat, rmat = np.linalg.qr(a)
    objective = cp.sum_squares(rmat @ z - qmat.T @ ys) + regularisation * top**2 * cp.sum_squares(z - norm * prior)
    constraints = []
    for i in range(n):
        xx, xy, xz, yy, yz, zz, mx, my, mz, m = (pi[PER_LINK * i + k] for k in range(10))
        tr = (xx + yy + zz) / 2
        block = cp.bmat(
            [
                [tr - xx, -xy, -xz, mx],
                [-xy, tr - yy, -yz, my],
                [-xz, -yz, tr - zz, mz],
                [mx, my, mz, m],
            ]
        )
        constraints.append((block + block.T) / 2 >> 0)
        constraints.append(pi[PER_LINK * i + 10 : PER_LINK * (i + 1)] >= 0)  # rotor inertia and friction
    problem = cp.Problem(cp.Minimize(objective), constraints)
    problem.solve(solver=cp.CLARABEL)
    if problem.status not in ("optimal", "optimal_inaccurate") or z.value is None:
        raise ConvergenceError(f"the physically consistent estimate failed: solver status {problem.status}")
    values = np.asarray(z.value, dtype=float) / norm
    residual = y - w_full @ values
    sv = np.linalg.svd(ws, compute_uv=False)
    return Estimate(
        "physically consistent (LMI)",
        names,
        values,
        np.full(p, np.nan),
        _per_joint_rms(residual, n),
        float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf"),
    )
