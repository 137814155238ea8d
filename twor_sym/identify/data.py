"""Measured motion: the CSV format ``twor-sym identify`` reads, and the numerical derivatives of ``q``.

The file has one header line and one row per sample, uniformly spaced in time, SI units (rad or m):

    t,q1,...,qn,tau1,...,taun                 (velocities and accelerations estimated from q)
    t,q1,...,qn,dq1,...,dqn,ddq1,...,ddqn,tau1,...,taun

Columns are found by name and may come in any order; a column of a joint the arm does not have (``q3`` for a
2-joint arm) is refused, other columns are ignored. ``dq`` and ``ddq``, when absent, are the first and
second derivatives of a Savitzky-Golay fit of ``q`` (SciPy's ``savgol_filter``, a local polynomial of degree 4
over a window of ``window`` samples: a zero-phase low-pass differentiator, as one uses on encoder readings), and
the samples within half a window of either end are dropped. The default window spans ``DERIVATIVE_WINDOW``
seconds whatever the rate (51 samples at 200 Hz, 251 at 1 kHz): a window of fixed length in samples would
differentiate faster data over a shorter time and amplify the encoder's quantisation.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from twor_sym._csv import read_columns
from twor_sym.errors import InvalidArgumentError

# A relative spread of the sampling steps this large is timing jitter, not a change of rate; the differentiator
# assumes uniform steps, and jitter of 1 % of a step changes its estimate of ddq by about 1 %.
JITTER = 0.01
DERIVATIVE_WINDOW = 0.25  # s: the default span of the differentiator's window


@dataclass(frozen=True)
class Measurements:
    """Samples of a motion: ``t`` (N,), s; ``q``, ``tau`` and, when measured or estimated, ``dq``, ``ddq`` (N, n)."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    dq: np.ndarray | None = None
    ddq: np.ndarray | None = None
    source: str = dataclasses.field(default="", compare=False)  # the file the samples were read from, for errors

    @property
    def n(self) -> int:
        """The number of joints."""
        return int(self.q.shape[1])

    def columns(self) -> dict[str, np.ndarray]:
        """The CSV columns, in the file's order."""
        out = {"t": self.t}
        groups = [("q", self.q)]
        if self.dq is not None and self.ddq is not None:
            groups += [("dq", self.dq), ("ddq", self.ddq)]
        groups.append(("tau", self.tau))
        for prefix, values in groups:
            for j in range(self.n):
                out[f"{prefix}{j + 1}"] = values[:, j]
        return out


def write_csv(data: Measurements) -> str:
    """The CSV text of ``data`` (17 significant digits: a round trip reads the same doubles)."""
    cols = data.columns()
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(cols)
    for row in zip(*cols.values()):
        writer.writerow([repr(float(v)) for v in row])
    return buf.getvalue()


def read_csv(path: str | Path, n: int, revolute: Sequence[bool] | None = None) -> Measurements:
    """The measurements of an ``n``-joint arm in the file ``path`` (format in the module docstring).

    Columns are found by their header names, in any order; a column of a joint the arm does not have (``q3`` for a
    2-joint arm) is refused, as is any column not of the format. A UTF-8 byte-order mark and blank lines are
    skipped; a file separated by semicolons or tabs is named as such. ``revolute`` (one flag per joint): joints
    whose angles are checked for looking like degrees (a ``UserWarning`` when a column spans more than a turn).
    """
    need = ["t", *(f"q{j}" for j in range(1, n + 1)), *(f"tau{j}" for j in range(1, n + 1))]
    optional = [f"{p}{j}" for p in ("dq", "ddq") for j in range(1, n + 1)]
    col, lines = read_columns(path, n, need, optional, f"t,q1..q{n},tau1..tau{n}", min_rows=10)

    def group(prefix: str) -> np.ndarray | None:
        names = [f"{prefix}{j}" for j in range(1, n + 1)]
        if not all(c in col for c in names):
            if any(c in col for c in names):
                raise InvalidArgumentError(f"{path}: give every column {prefix}1..{prefix}{n}, or none of them")
            return None
        return np.stack([col[c] for c in names], axis=1)

    t = col["t"]
    steps = np.diff(t)
    if (steps <= 0).any():
        bad = int(np.argmax(steps <= 0)) + 1
        raise InvalidArgumentError(f"{path}, line {lines[bad]}: the times t must increase strictly")
    dq, ddq = group("dq"), group("ddq")
    if (dq is None) != (ddq is None):
        raise InvalidArgumentError(f"{path}: give both dq1..dq{n} and ddq1..ddq{n}, or neither")
    q = group("q")
    assert q is not None  # every q column is required above
    for j, rev in enumerate(revolute or ()):
        span = float(q[:, j].max() - q[:, j].min())
        if rev and span > 2 * math.pi:
            warnings.warn(
                f"{path}: q{j + 1} spans {span:.4g} rad, more than a turn; if the angles are in degrees, convert "
                "them to radians (twor-sym reads SI units)",
                UserWarning,
                stacklevel=2,
            )
    return Measurements(t, q, group("tau"), dq, ddq, source=str(path))  # type: ignore[arg-type]


def default_window(dt: float) -> int:
    """The odd number of samples, at least 7, spanning ``DERIVATIVE_WINDOW`` s at sample spacing ``dt`` (s)."""
    return max(7, 2 * int(round(DERIVATIVE_WINDOW / 2 / dt)) + 1)


def with_derivatives(data: Measurements, window: int | None = None) -> Measurements:
    """``data`` with ``dq`` and ``ddq`` (estimated from ``q`` when not measured; see the module docstring).

    ``window``: samples of the differentiator (odd, >= 7); by default those spanning ``DERIVATIVE_WINDOW`` s.
    """
    if data.dq is not None and data.ddq is not None:
        return data
    try:
        from scipy.signal import savgol_filter
    except ImportError as exc:
        raise ImportError("estimating dq and ddq from q needs SciPy: pip install 'twor-sym[identify]'") from exc
    steps = np.diff(data.t)
    dt = float(np.median(steps))
    worst = int(np.argmax(np.abs(steps - dt)))
    if abs(steps[worst] - dt) > JITTER * dt:
        where = f"{data.source}: " if data.source else ""
        raise InvalidArgumentError(
            f"{where}the samples are not uniformly spaced in time (step {worst + 1} is {steps[worst]:.6g} s, the "
            f"median step {dt:.6g} s; allowed: within {100 * JITTER:g} % of it); dq and ddq can only be estimated "
            "from uniform samples: resample the file, or give dq and ddq columns"
        )
    if window is None:
        window = default_window(dt)
    if window % 2 == 0 or window < 7:
        raise InvalidArgumentError(f"window must be an odd number of samples >= 7, got {window}")
    if data.t.size < 3 * window:
        raise InvalidArgumentError(f"{data.t.size} samples; estimating dq and ddq needs at least {3 * window}")
    dq = savgol_filter(data.q, window, 4, deriv=1, delta=dt, axis=0)
    ddq = savgol_filter(data.q, window, 4, deriv=2, delta=dt, axis=0)
    keep = slice(window // 2, data.t.size - window // 2)
    return Measurements(data.t[keep], data.q[keep], data.tau[keep], dq[keep], ddq[keep])
