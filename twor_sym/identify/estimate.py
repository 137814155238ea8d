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

import warnings
from dataclasses import dataclass
from typing import cast

import numpy as np

from twor_sym.errors import ConvergenceError, InvalidArgumentError

PER_LINK = 13  # parameters per link: ten inertial, three of the joint's drive
_BLOCK_ROWS = 4096  # rows per block of the QR reduction (a block of 100 columns is 3 MB)


@dataclass(frozen=True)
class Estimate:
    """Estimated parameters and what the data say about them."""

    method: str
    names: tuple[str, ...]
    values: np.ndarray
    std: np.ndarray  # standard deviations (NaN where the method gives none)
    residual_rms: np.ndarray  # per joint, N m (N)
    condition: float  # of the (weighted) observation matrix
    # least squares: "solved"; the physically consistent estimate: Clarabel's "optimal" or "optimal_inaccurate"
    status: str = "solved"

    @property
    def relative_std(self) -> np.ndarray:
        """``std / |value|`` (inf for a value of zero)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.values != 0, self.std / np.abs(self.values), np.inf)


def _check(w: np.ndarray, y: np.ndarray, n: int) -> None:
    if w.ndim != 2 or y.shape != (w.shape[0],):
        raise InvalidArgumentError(f"W must be (m, p) and y (m,), got {w.shape} and {y.shape}")
    if w.shape[0] % n:
        raise InvalidArgumentError(f"the rows of W must be whole samples of {n} joints, got {w.shape[0]}")
    if w.shape[0] <= w.shape[1]:
        raise InvalidArgumentError(f"{w.shape[0]} equations for {w.shape[1]} parameters: record more samples")
    if not (np.isfinite(w).all() and np.isfinite(y).all()):
        raise InvalidArgumentError("the observations hold NaN or infinity")


def _per_joint_rms(residual: np.ndarray, n: int) -> np.ndarray:
    return np.sqrt(np.mean(residual.reshape(-1, n) ** 2, axis=0))


def _reduced(a: np.ndarray, b: np.ndarray, scale: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """``(R, Q^T b, rho)`` of ``a = QR`` (rows scaled by ``scale``), so that ``|a x - b|^2 = |R x - Q^T b|^2 + rho^2``.

    The QR of ``[a | b]`` without forming ``Q`` (Householder, LAPACK ``geqrf``), taken block of rows by block of
    rows, each block stacked under the triangle of those before it (a tall-skinny QR): the least-squares
    problems here have one row per sample and joint (10^5 and more) and tens of columns, and every later step
    works on the ``p x p`` triangle. This is the standard, stable reduction (Golub and Van Loan, 5.3.3); the
    normal equations would square the condition number.
    """
    m, p = a.shape
    r = np.zeros((0, p + 1))
    for start in range(0, m, _BLOCK_ROWS):
        rows = slice(start, start + _BLOCK_ROWS)
        block = np.column_stack([a[rows], b[rows]])
        if scale is not None:
            block *= scale[rows, None]
        r = cast(np.ndarray, np.linalg.qr(np.vstack([r, block]), mode="r"))  # mode "r": the triangle alone
    return r[:p, :p], r[:p, p], float(abs(r[p, p])) if r.shape[0] > p else 0.0


def _solve(
    w: np.ndarray, y: np.ndarray, names: tuple[str, ...], n: int, method: str, scale: np.ndarray | None
) -> Estimate:
    """Least squares on rows scaled by ``scale`` (per row; ``None``: unscaled), with the scaled problem's covariance."""
    m, p = w.shape
    r, qty, rho = _reduced(w, y, scale)
    # the rank threshold lstsq would apply to the scaled W itself (its singular values are R's)
    values, _, rank, sv = np.linalg.lstsq(r, qty, rcond=np.finfo(float).eps * max(m, p))
    if rank < p:
        raise InvalidArgumentError(
            f"the observations determine only {rank} of {p} parameters: the motion does not excite them; "
            "use an exciting trajectory (twor_sym.identify.optimise_excitation)"
        )
    dof = m - p
    s2 = rho**2 / dof
    r_inv = np.linalg.inv(r)
    cov = s2 * (r_inv @ r_inv.T)  # s^2 (W^T W)^-1 = s^2 R^-1 R^-T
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
    return _solve(w, y, names, n, "ordinary least squares", None)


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


def pseudo_inertia_min_eigenvalues(values: np.ndarray, n: int) -> np.ndarray:
    """The smallest eigenvalue of each of the ``n`` links' pseudo-inertias, from their 13 parameters each, (n,)."""
    return np.array([np.linalg.eigvalsh(pseudo_inertia(link))[0] for link in np.reshape(values, (n, -1))])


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
        raise InvalidArgumentError(
            f"W must have the 13 n = {PER_LINK * n} columns of the full regressor, got {w_full.shape[1]}"
        )
    rows = w_full.shape[0] // n
    scale = None if weights is None else np.tile(1.0 / np.asarray(weights, dtype=float), rows)
    p = w_full.shape[1]
    prior = np.zeros(p) if prior is None else np.asarray(prior, dtype=float)
    # |W_s pi - y_s|^2 = |R pi - Q^T y_s|^2 + const with W_s = QR (the rows scaled): the program holds p rows, not
    # one per sample. It solves for z = |column| * pi, since the columns of W differ by orders of magnitude and
    # the scaled ones do not: A = W_s D^-1 = Q (R D^-1), and R's columns have W_s's norms.
    r_ws, qty, _ = _reduced(w_full, y, scale)
    norm = np.linalg.norm(r_ws, axis=0)
    norm = np.where(norm > 0, norm, 1.0)
    rmat = r_ws / norm
    top = float(np.linalg.svd(rmat, compute_uv=False)[0])  # A's largest singular value
    z = cp.Variable(p)
    pi = cp.multiply(1.0 / norm, z)
    objective = cp.sum_squares(rmat @ z - qty) + regularisation * top**2 * cp.sum_squares(z - norm * prior)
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
    with warnings.catch_warnings():
        # cvxpy's own "Solution may be inaccurate" (Clarabel's AlmostSolved) is replaced by the warning below,
        # which says what it means for this estimate
        warnings.filterwarnings("ignore", message="Solution may be inaccurate", category=UserWarning)
        problem.solve(solver=cp.CLARABEL)
    if problem.status not in ("optimal", "optimal_inaccurate") or z.value is None:
        raise ConvergenceError(f"the physically consistent estimate failed: solver status {problem.status}")
    values = np.asarray(z.value, dtype=float) / norm
    if problem.status == "optimal_inaccurate":
        worst = float(pseudo_inertia_min_eigenvalues(values, n).min())
        warnings.warn(
            "the physically consistent estimate is inaccurate by Clarabel's own test (status optimal_inaccurate, "
            f"'almost solved'): its pseudo-inertias are positive semidefinite only within the solver's tolerance "
            f"(smallest eigenvalue {worst:.3g}); its fit and validation figures still hold as computed",
            RuntimeWarning,
            stacklevel=2,
        )
    residual = y - w_full @ values
    sv = np.linalg.svd(r_ws, compute_uv=False)  # W_s's singular values
    return Estimate(
        "physically consistent (LMI)",
        names,
        values,
        np.full(p, np.nan),
        _per_joint_rms(residual, n),
        float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf"),
        str(problem.status),
    )
