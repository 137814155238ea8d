"""Measured motion: the CSV format ``twor-sym identify`` reads, and the numerical derivatives of ``q``.

The file has one header line and one row per sample, uniformly spaced in time, SI units (rad or m):

    t,q1,...,qn,tau1,...,taun                 (velocities and accelerations estimated from q)
    t,q1,...,qn,dq1,...,dqn,ddq1,...,ddqn,tau1,...,taun

Columns may come in any order; other columns are ignored. ``dq`` and ``ddq``, when absent, are the first and
second derivatives of a Savitzky-Golay fit of ``q`` (SciPy's ``savgol_filter``, a local polynomial of degree 4
over a window of ``window`` samples: a zero-phase low-pass differentiator, as one uses on encoder readings), and
the samples within half a window of either end are dropped. The default window spans ``DERIVATIVE_WINDOW``
seconds whatever the rate (51 samples at 200 Hz, 251 at 1 kHz): a window of fixed length in samples would
differentiate faster data over a shorter time and amplify the encoder's quantisation.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MAX_ROWS = 5_000_000
DERIVATIVE_WINDOW = 0.25  # s: the default span of the differentiator's window


@dataclass(frozen=True)
class Measurements:
    """Samples of a motion: ``t`` (N,), s; ``q``, ``tau`` and, when measured or estimated, ``dq``, ``ddq`` (N, n)."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    dq: np.ndarray | None = None
    ddq: np.ndarray | None = None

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


def read_csv(path: str | Path, n: int) -> Measurements:
    """The measurements of an ``n``-joint arm in the file ``path`` (format in the module docstring)."""
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot be read as text ({exc.__class__.__name__}: {exc})") from None
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise ValueError(f"{path}: empty; expected a header t,q1..q{n},tau1..tau{n}")
    header = [h.strip() for h in rows[0]]
    if len(rows) - 1 > MAX_ROWS:
        raise ValueError(f"{path}: {len(rows) - 1} rows; at most {MAX_ROWS} are read")
    need = ["t", *(f"q{j}" for j in range(1, n + 1)), *(f"tau{j}" for j in range(1, n + 1))]
    missing = [c for c in need if c not in header]
    if missing:
        raise ValueError(f"{path}: missing columns {', '.join(missing)}; the header must hold {','.join(need)}")
    if len(set(header)) != len(header):
        raise ValueError(f"{path}: a column name repeats in the header")
    values = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ValueError(f"{path}, line {i}: {len(row)} fields; the header has {len(header)}")
        for k, field in enumerate(row):
            try:
                v = float(field)
            except ValueError:
                raise ValueError(f"{path}, line {i}, column {header[k]}: {field!r} is not a number") from None
            if not math.isfinite(v):
                raise ValueError(f"{path}, line {i}, column {header[k]}: {field!r} is not finite")
            values[i - 2, k] = v
    if values.shape[0] < 10:
        raise ValueError(f"{path}: {values.shape[0]} samples; at least 10 are needed")
    col = {h: values[:, k] for k, h in enumerate(header)}

    def group(prefix: str) -> np.ndarray | None:
        names = [f"{prefix}{j}" for j in range(1, n + 1)]
        if not all(c in col for c in names):
            return None
        return np.stack([col[c] for c in names], axis=1)

    t = col["t"]
    steps = np.diff(t)
    if (steps <= 0).any():
        raise ValueError(f"{path}: the times t must increase strictly (line {int(np.argmax(steps <= 0)) + 3})")
    dq, ddq = group("dq"), group("ddq")
    if (dq is None) != (ddq is None):
        raise ValueError(f"{path}: give both dq1..dq{n} and ddq1..ddq{n}, or neither")
    return Measurements(t, group("q"), group("tau"), dq, ddq)  # type: ignore[arg-type]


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
    if np.abs(steps - dt).max() > 1e-6 * dt:
        raise ValueError("the samples are not uniformly spaced in time; dq and ddq can only be estimated then")
    if window is None:
        window = default_window(dt)
    if window % 2 == 0 or window < 7:
        raise ValueError(f"window must be an odd number of samples >= 7, got {window}")
    if data.t.size < 3 * window:
        raise ValueError(f"{data.t.size} samples; estimating dq and ddq needs at least {3 * window}")
    dq = savgol_filter(data.q, window, 4, deriv=1, delta=dt, axis=0)
    ddq = savgol_filter(data.q, window, 4, deriv=2, delta=dt, axis=0)
    keep = slice(window // 2, data.t.size - window // 2)
    return Measurements(data.t[keep], data.q[keep], data.tau[keep], dq[keep], ddq[keep])
