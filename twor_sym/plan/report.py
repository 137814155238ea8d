"""The report of ``twor-sym plan``: a figure of both postures and ``report.md``.

The figure sets each optimal motion against its reference motions; the report gives the ranked table, the
certificates, and whether the references rank the postures as the optima do.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from twor_sym.plan.certify import FINE_STEP
from twor_sym.plan.postures import PostureResult


def plan_figure(results: dict[str, PostureResult], arm: Any) -> bytes:
    """PNG: per posture (column), the joint angles, torques and joint powers in time.

    The optimal motion is solid, each reference motion dashed (its torques by the runtime's inverse dynamics).
    """
    from twor_sym._plotting import png, pyplot

    plt = pyplot("plan", "paper")
    fig, axes = plt.subplots(3, len(results), figsize=(5.2 * len(results), 8.5), sharex="col", squeeze=False)
    for col, (elbow, r) in enumerate(results.items()):
        t = np.linspace(0.0, r.plan.duration, int(round(r.plan.duration / FINE_STEP)) + 1)
        q, dq, _, tau = r.plan(t)
        curves = [("optimal", "-", t, q, tau, dq)]
        for name, motion in r.reference_motions.items():
            tr = np.linspace(0.0, motion.duration, int(round(motion.duration / FINE_STEP)) + 1)
            qr, dqr, ddqr = motion.evaluate(tr)
            curves.append((name.replace("_", " "), "--", tr, qr, arm.inverse_dynamics(qr, dqr, ddqr), dqr))
        for label, style, tt, qq, taus, dqs in curves:
            for j in range(qq.shape[1]):
                axes[0, col].plot(tt, qq[:, j], style, color=f"C{j}", label=f"q{j + 1}, {label}")
                axes[1, col].plot(tt, taus[:, j], style, color=f"C{j}", label=f"tau{j + 1}, {label}")
                axes[2, col].plot(tt, taus[:, j] * dqs[:, j], style, color=f"C{j}", label=f"p{j + 1}, {label}")
        axes[0, col].set_title(f"elbow {elbow}: {r.plan.objective} {r.plan.cost:.1f}")
        for row, unit in enumerate(("angle (rad)", "torque (N m)", "joint power (W)")):
            axes[row, col].set_ylabel(unit)
            axes[row, col].grid(alpha=0.3)
            axes[row, col].legend(fontsize=7)
        axes[2, col].set_xlabel("t (s)")
    fig.tight_layout()
    return png(fig)


def plan_report(summary: dict[str, Any], results: dict[str, PostureResult], files: list[str]) -> str:
    """``report.md``, from ``twor_sym/templates/plan.md.jinja``."""
    from twor_sym._templates import environment

    ranked = sorted(results.values(), key=lambda r: r.plan.cost)
    reference_ranking = None
    names = set.intersection(*(set(r.references) for r in ranked)) if ranked else set()
    if len(ranked) == 2 and names:
        name = sorted(names)[0]
        cheaper = min(ranked, key=lambda r: r.references[name]).elbow
        reference_ranking = {"name": name.replace("_", " "), "cheaper": cheaper, "agrees": cheaper == ranked[0].elbow}
    return (
        environment("paper")
        .get_template("plan.md.jinja")
        .render(s=summary, ranked=ranked, reference_ranking=reference_ranking, files=files)
    )
