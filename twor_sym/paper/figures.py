"""The study's figures (matplotlib, PNG) and the animation of both postures (GIF, Pillow).

Both libraries are in the ``paper`` extra and imported only here, when a figure is drawn.
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np

from twor_sym._plotting import legend_below, png, pyplot
from twor_sym.paper.data import POSTURES
from twor_sym.paper.study import PostureRun
from twor_sym.twor import TwoR


def _pyplot() -> Any:
    return pyplot("paper", "paper", pillow=True)


def figures(runs: dict[str, PostureRun], title: str) -> dict[str, bytes]:
    """The study's figures as PNG bytes, by file name."""
    plt = _pyplot()

    colors = {"elbow_up": "tab:red", "elbow_down": "tab:blue"}
    label = {"elbow_up": "elbow up", "elbow_down": "elbow down"}
    out: dict[str, bytes] = {}

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for p, run in runs.items():
        for j, ax in enumerate(axes):
            ax.plot(run.t, run.q[:, j], color=colors[p], label=label[p])
    for j, ax in enumerate(axes):
        ax.set(xlabel="time t (s)", ylabel=f"joint angle θ{j + 1} (rad)", title=f"θ{j + 1}(t)")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Joint angles: {title}")
    legend_below(fig, axes)
    out["joint_angles.png"] = png(fig)

    fig, ax = plt.subplots(figsize=(5.5, 5))
    for p, run in runs.items():
        style = "-" if p == "elbow_up" else "--"
        ax.plot(run.p[:, 0], run.p[:, 1], style, color=colors[p], label=f"{label[p]} end effector")
    ax.set(xlabel="x (m)", ylabel="y (m)", title=f"End-effector path: {title}", aspect="equal")
    ax.grid(True, alpha=0.3)
    legend_below(fig, ax, columns=2)
    out["end_effector_path.png"] = png(fig)

    fig, axes = plt.subplots(2, 4, figsize=(14, 6), sharex=True)
    for row, p in enumerate(POSTURES):
        run = runs[p]
        for link in (0, 1):
            for k, axis in enumerate("xy"):
                ax = axes[row, 2 * k + link]
                ax.plot(run.t, run.com[:, link, k], color=colors[p])
                ax.set(title=f"link {link + 1} ({axis}), {label[p]}", ylabel=f"{axis} of centre of mass (m)")
                ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time t (s)")
    fig.suptitle(f"Centres of mass (the paper's Figures 21-28): {title}")
    fig.tight_layout()
    out["centres_of_mass.png"] = png(fig)

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for p, run in runs.items():
        axes[0].plot(run.t, run.kinetic, color=colors[p], label=label[p])
        axes[1].plot(run.t, run.potential, color=colors[p], label=label[p])
    axes[0].set(xlabel="time t (s)", ylabel="kinetic energy K (J)", title="Kinetic energy (Figure 29)")
    axes[1].set(xlabel="time t (s)", ylabel="potential energy V (J)", title="Potential energy (Figure 30)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    legend_below(fig, axes)
    out["energies.png"] = png(fig)

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for p, run in runs.items():
        for j, ax in enumerate(axes):
            ax.plot(run.t, run.tau[:, j], color=colors[p], label=label[p])
    for j, ax in enumerate(axes):
        ax.set(
            xlabel="time t (s)", ylabel=f"joint torque τ{j + 1} (N m)", title=f"Joint torque {j + 1} (Figure {31 + j})"
        )
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    legend_below(fig, axes)
    out["torques.png"] = png(fig)
    return out


def animation_gif(arm: TwoR, runs: dict[str, PostureRun], frames: int = 41) -> bytes:
    """Both postures moving side by side, as GIF bytes."""
    plt = _pyplot()
    from PIL import Image

    reach = arm.reach[1] * 1.1
    images = []
    count = len(runs["elbow_up"].t)
    for k in np.linspace(0, count - 1, frames).round().astype(int):
        fig, axes = plt.subplots(1, 2, figsize=(8, 4))
        for ax, p in zip(axes, POSTURES):
            run = runs[p]
            poses = arm.link_poses(run.q[k])
            xs = [0.0, poses[0, 0, 3], poses[1, 0, 3]]
            ys = [0.0, poses[0, 1, 3], poses[1, 1, 3]]
            ax.plot(run.p[: k + 1, 0], run.p[: k + 1, 1], ":", color="gray")
            ax.plot(xs, ys, "-o", color="tab:red" if p == "elbow_up" else "tab:blue", lw=3)
            ax.set(
                xlim=(-reach, reach),
                ylim=(-reach, reach),
                aspect="equal",
                xlabel="x (m)",
                ylabel="y (m)",
                title=f"{p.replace('_', ' ')}, t = {run.t[k]:.2f} s",
            )
            ax.grid(True, alpha=0.3)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=60)
        plt.close(fig)
        images.append(Image.open(io.BytesIO(buf.getvalue())).convert("P", palette=Image.Palette.ADAPTIVE))
    out = io.BytesIO()
    images[0].save(out, format="GIF", save_all=True, append_images=images[1:], duration=80, loop=0)
    return out.getvalue()
