"""The reports of ``twor-sym plan`` (a figure of both postures and ``report.md``) and ``twor-sym map``.

The figure sets each optimal motion against its reference motions; the report gives the ranked table, the
certificates, and whether the references rank the postures as the optima do.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from twor_sym.plan.certify import FINE_STEP
from twor_sym.plan.postures import PostureResult
from twor_sym.plan.workspace import PostureMap
from twor_sym.view import view_html


def plan_figure(results: dict[str, PostureResult], arm: Any) -> bytes:
    """PNG: per posture (column), the joint angles, torques and joint powers in time.

    The optimal motion is solid, each reference motion dashed (its torques by the runtime's inverse dynamics).
    """
    from twor_sym._plotting import clip_spikes, legend_below, png, pyplot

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
                axes[0, col].plot(tt, qq[:, j], style, color=f"C{j}", label=f"joint {j + 1}, {label}")
                axes[1, col].plot(tt, taus[:, j], style, color=f"C{j}", label=f"joint {j + 1}, {label}")
                axes[2, col].plot(tt, taus[:, j] * dqs[:, j], style, color=f"C{j}", label=f"joint {j + 1}, {label}")
        clip_spikes(axes[1, col], [c[4] for c in curves], "N m")
        clip_spikes(axes[2, col], [c[4] * c[5] for c in curves], "W")
        axes[0, col].set_title(f"elbow {elbow}: {r.plan.objective} {r.plan.cost:.1f}")
        for row, unit in enumerate(("joint angle (rad)", "joint torque (N m)", "joint power (W)")):
            axes[row, col].set_ylabel(unit)
            axes[row, col].grid(alpha=0.3)
        axes[2, col].set_xlabel("time t (s)")
    legend_below(fig, axes, columns=2 * len(curves))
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


def plan_files(summary: dict[str, Any], results: dict[str, PostureResult], arm: Any) -> dict[str, bytes]:
    """The files of ``twor-sym plan``.

    ``summary.json``, ``plan_elbow_<e>.csv`` (every 1 ms), the figure, the 3-D view (``view.html``, playing both
    motions), the report.
    """
    files = {"summary.json": (json.dumps(summary, indent=2, allow_nan=False) + "\n").encode()}
    motions = {}
    for e, r in results.items():
        t = np.linspace(0.0, r.plan.duration, int(round(r.plan.duration / FINE_STEP)) + 1)
        q, dq, ddq, tau = r.plan(t)
        motions[f"elbow {e}"] = (t, q)
        header = "t," + ",".join(f"{k}{j}" for k in ("q", "dq", "ddq", "tau") for j in (1, 2))
        rows = np.column_stack([t, q, dq, ddq, tau])
        files[f"plan_elbow_{e}.csv"] = (
            header + "\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in rows) + "\n"
        ).encode()
    files["plan.png"] = plan_figure(results, arm)
    files["view.html"] = view_html(arm, motions).encode()  # the same 1 ms samples as the CSV files
    files["report.md"] = plan_report(summary, results, sorted([*files, "report.md"])).encode()
    return files


def map_files(result: PostureMap) -> dict[str, bytes]:
    """The files of ``twor-sym map``: ``map.json`` (the summary), ``map.csv`` and ``map.png``."""
    return {
        "map.json": (json.dumps(result.summary(), indent=2, allow_nan=False) + "\n").encode(),
        "map.csv": result.csv().encode(),
        "map.png": map_figure(result),
    }


def map_figure(result: PostureMap) -> bytes:
    """The map as a PNG: for the quintic and the optimal moves, the ratio of the elbows' costs (log scale)."""
    from twor_sym._plotting import legend_below, png, pyplot

    plt = pyplot("map", "paper")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), sharey=True)
    x, y = result.targets[:, 0], result.targets[:, 1]
    panels = (("quintic", "quintic rest-to-rest move"), ("optimal", f"optimal move ({result.objective})"))
    for ax, (kind, title) in zip(axes, panels):
        costs = result.quintic if kind == "quintic" else result.optimal
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.log10(costs[:, 0] / costs[:, 1])  # symmetric: elbow up twice as costly is +0.3, half is -0.3
        known = np.isfinite(s)
        limit = max(float(np.abs(s[known]).max()) if known.any() else 1.0, 1e-3)
        ax.scatter(x[~known], y[~known], c="0.85", s=18, marker="s", label="not costed")
        sc = ax.scatter(x[known], y[known], c=s[known], cmap="RdBu", vmin=-limit, vmax=limit, s=30, marker="s")
        ax.plot(*result.start, marker="*", color="k", markersize=12, label="start")
        ax.set_title(title)
        ax.set_xlabel("x (m)")
        ax.set_aspect("equal")
        fig.colorbar(sc, ax=ax, label="log10(cost up / cost down): > 0 where elbow down is cheaper")
    axes[0].set_ylabel("y (m)")
    fig.suptitle(f"Which elbow costs less from {result.start}, {result.duration:g} s moves")
    legend_below(fig, axes, columns=2)
    return png(fig)
