"""``identify``: an arm's parameters from measured motion, validated, and ``write_identification`` to a directory.

The base parameters are estimated by ordinary and weighted least squares on the base regressor; the standard
parameters of every link by the physically consistent estimate (``estimate.physically_consistent``). The
validation predicts the torques of a second motion (a file, or the last 30 % of the samples when none is
given) with the weighted estimate and reports the RMS error relative to the measured RMS torque, per joint.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from twor_sym._io import write_directory
from twor_sym.arm import SerialArm
from twor_sym.errors import InvalidArgumentError
from twor_sym.identify.data import Measurements, with_derivatives, write_csv
from twor_sym.identify.estimate import (
    Estimate,
    least_squares,
    physically_consistent,
    pseudo_inertia_min_eigenvalues,
    weighted_least_squares,
)

HOLDOUT = 0.3  # the fraction of the samples kept for validation when no validation file is given


@dataclass(frozen=True)
class Fit:
    """Measured against predicted torques along one motion (``data``, with its derivatives)."""

    data: Measurements
    predicted: np.ndarray

    @property
    def t(self) -> np.ndarray:
        """The sample times, s."""
        return self.data.t

    @property
    def measured(self) -> np.ndarray:
        """The measured torques, (N, n)."""
        return self.data.tau

    @property
    def relative_rms(self) -> np.ndarray:
        """Per joint: RMS of the prediction error over the RMS of the measured torque."""
        err = np.sqrt(np.mean((self.predicted - self.measured) ** 2, axis=0))
        return err / np.sqrt(np.mean(self.measured**2, axis=0))

    @property
    def total_relative_rms(self) -> float:
        """All joints together: |predicted - measured| / |measured| over every sample."""
        return float(np.linalg.norm(self.predicted - self.measured) / np.linalg.norm(self.measured))


@dataclass(frozen=True)
class Identification:
    """The estimates of one arm from one data set, and how well they predict."""

    arm: SerialArm
    ols: Estimate
    wls: Estimate
    consistent: Estimate | None
    fit: Fit
    validation: Fit
    samples: int

    @property
    def consistent_base(self) -> np.ndarray | None:
        """The base parameters of the physically consistent estimate, ``K pi``."""
        return None if self.consistent is None else self.arm.base_grouping() @ self.consistent.values

    def pseudo_inertia_eigenvalues(self) -> np.ndarray | None:
        """The smallest eigenvalue of each link's pseudo-inertia in the consistent estimate (all >= 0)."""
        if self.consistent is None:
            return None
        return pseudo_inertia_min_eigenvalues(self.consistent.values, self.arm.n)

    def summary(self) -> dict[str, Any]:
        """``summary.json``."""
        out: dict[str, Any] = {
            "arm": self.arm.name,
            "samples": self.samples,
            "base_parameters": len(self.wls.names),
            "standard_parameters": len(self.arm.inertial_parameter_names),
            "condition_number": self.wls.condition,
            "estimates": {
                name: {
                    "ols": float(self.ols.values[k]),
                    "ols_std": float(self.ols.std[k]),
                    "wls": float(self.wls.values[k]),
                    "wls_std": float(self.wls.std[k]),
                }
                for k, name in enumerate(self.wls.names)
            },
            "fit_relative_rms": self.fit.relative_rms.tolist(),
            "validation_relative_rms": self.validation.relative_rms.tolist(),
            "validation_total_relative_rms": self.validation.total_relative_rms,
        }
        base = self.consistent_base
        if base is not None and self.consistent is not None:
            out["consistent"] = {
                "standard_parameters": dict(zip(self.consistent.names, map(float, self.consistent.values))),
                "base_parameters": dict(zip(self.wls.names, map(float, base))),
                "pseudo_inertia_min_eigenvalues": self.pseudo_inertia_eigenvalues().tolist(),  # type: ignore[union-attr]
                "solver_status": self.consistent.status,
            }
        return out


def observations(arm: SerialArm, data: Measurements, full: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``(W, y)``: the base (or ``full``) regressor and the torques stacked over the samples."""
    if data.dq is None or data.ddq is None:
        raise InvalidArgumentError(
            "the measurements need dq and ddq (twor_sym.identify.with_derivatives estimates them)"
        )
    y_fn = arm.regressor if full else arm.base_regressor
    w = y_fn(data.q, data.dq, data.ddq)
    return w.reshape(-1, w.shape[-1]), data.tau.reshape(-1)


def _split(data: Measurements) -> tuple[Measurements, Measurements]:
    cut = int(round(data.t.size * (1 - HOLDOUT)))

    def part(s: slice) -> Measurements:
        return Measurements(
            data.t[s],
            data.q[s],
            data.tau[s],
            None if data.dq is None else data.dq[s],
            None if data.ddq is None else data.ddq[s],
        )

    return part(slice(0, cut)), part(slice(cut, None))


def identify(
    arm: SerialArm,
    data: Measurements,
    validation: Measurements | None = None,
    *,
    window: int | None = None,
    consistent: bool = True,
) -> Identification:
    """Estimate ``arm``'s parameters from ``data`` and validate them on ``validation`` (see the module doc)."""
    if data.n != arm.n or (validation is not None and validation.n != arm.n):
        raise InvalidArgumentError(f"{arm.name} has {arm.n} joints; the measurements have {data.n}")
    data = with_derivatives(data, window)
    if validation is None:
        data, validation = _split(data)
    else:
        validation = with_derivatives(validation, window)
    names = arm.base_parameter_names
    w, y = observations(arm, data)
    ols = least_squares(w, y, names, arm.n)
    wls = weighted_least_squares(w, y, names, arm.n)
    best = None
    if consistent:
        wf, _ = observations(arm, data, full=True)
        best = physically_consistent(wf, y, arm.inertial_parameter_names, arm.n, weights=ols.residual_rms)
    wv, _ = observations(arm, validation)
    fit = Fit(data, (w @ wls.values).reshape(-1, arm.n))
    check = Fit(validation, (wv @ wls.values).reshape(-1, arm.n))
    return Identification(arm, ols, wls, best, fit, check, int(data.t.size))


def _figure(fits: dict[str, Fit], joint_types: tuple[str, ...]) -> bytes:
    from twor_sym._plotting import legend_below, png, pyplot

    plt = pyplot("identify", "identify")
    n = len(joint_types)
    fig, axes = plt.subplots(n, len(fits), figsize=(6 * len(fits), 1.8 * n + 1), squeeze=False, sharex="col")
    for c, (title, fit) in enumerate(fits.items()):
        for j in range(n):
            ax = axes[j, c]
            ax.plot(fit.t, fit.measured[:, j], lw=0.6, color="0.6", label="measured")
            ax.plot(fit.t, fit.predicted[:, j], lw=0.9, color="C0", label="predicted")
            unit = "N" if joint_types[j] == "prismatic" else "N m"
            ax.set_ylabel(f"{'force' if unit == 'N' else 'torque'} {j + 1} ({unit})")
            ax.grid(alpha=0.3)
        axes[0, c].set_title(title)
        axes[-1, c].set_xlabel("time t (s)")
    legend_below(fig, axes, columns=2)
    return png(fig)


def _estimates_csv(result: Identification) -> str:
    lines = ["name,ols,ols_std,wls,wls_std" + (",consistent" if result.consistent is not None else "")]
    base = result.consistent_base
    for k, name in enumerate(result.wls.names):
        row = [
            name,
            *(
                repr(float(v))
                for v in (result.ols.values[k], result.ols.std[k], result.wls.values[k], result.wls.std[k])
            ),
        ]
        if base is not None:
            row.append(repr(float(base[k])))
        lines.append(",".join(row))
    return "\n".join(lines) + "\n"


def write_identification(
    result: Identification, out: str | Path, data: Measurements | None = None, extra: dict[str, bytes] | None = None
) -> list[str]:
    """Write ``summary.json``, ``estimates.csv``, ``torques.png`` and ``report.md`` (and ``data.csv``) into ``out``.

    ``extra`` adds files (relative name -> bytes).
    The directory is replaced whole; non-finite results are refused before anything is written.
    """
    from twor_sym._templates import environment

    summary = result.summary()
    text = json.dumps(summary, indent=2, allow_nan=False)  # ValueError on NaN: nothing written
    files = {
        "summary.json": (text + "\n").encode(),
        "estimates.csv": _estimates_csv(result).encode(),
        "torques.png": _figure(
            {"identification": result.fit, "validation": result.validation}, tuple(result.arm.joint_types)
        ),
    }
    if data is not None:
        files["data.csv"] = write_csv(data).encode()
    files.update(extra or {})
    report = environment("identify").get_template("identify.md.jinja").render(r=result, s=summary, files=sorted(files))
    files["report.md"] = report.encode()
    write_directory(files, Path(out))
    return sorted(files)
