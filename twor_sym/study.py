"""The paper's study: elbow up against elbow down, the same target in the same time (Section 5, the Appendix).

Energies and torques along the way, checked against the paper's printed numbers, and extended.

``run_paper_study`` is ``twor-sym paper``. All quantities are SI; the paper's degrees appear only where its
printed values are compared.
"""

from __future__ import annotations

import argparse
import base64
import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from twor_sym._io import write_atomic
from twor_sym.trajectory import JointPolynomials, paper_trajectory, quintic_rest_to_rest
from twor_sym.twor import TwoR

POSTURES = ("elbow_up", "elbow_down")
HOME = (2.0, 0.0)
TARGET = (0.86, 1.5)
# The SolidWorks link of the paper's Figure 5: mass, centre of mass from the joint, Izz about the centre of mass.
SOLIDWORKS_LINK = {"m": 16.9219, "lc": 0.4815, "I": 1.37887}

# Table 2 as printed (strings keep the printed precision): time, then theta1, theta2 (deg), px, py (m) for elbow
# down, then the same for elbow up.
PAPER_TABLE_2 = [
    ["0", "0", "0", "2", "0", "0", "0", "2", "0"],
    ["0.1", "0.11", "0.015", "1.99", "0.004", "0.126", "-0.015", "1.99", "0.004"],
    ["0.2", "0.49", "0.16", "1.99", "0.02", "0.65", "-0.16", "1.99", "0.02"],
    ["0.3", "1.25", "0.67", "2", "0.05", "1.92", "-0.67", "2", "0.05"],
    ["0.4", "2.49", "1.92", "1.996", "0.12", "4.41", "-1.92", "1.996", "0.12"],
    ["0.5", "4.37", "4.37", "1.98", "0.21", "8.75", "-4.37", "1.98", "0.21"],
    ["0.6", "7.05", "8.64", "1.95", "0.39", "15.69", "-8.67", "1.95", "0.39"],
    ["0.7", "10.73", "15.43", "1.88", "0.62", "26.16", "-15.43", "1.88", "0.62"],
    ["0.8", "15.61", "25.6", "1.71", "0.927", "41.21", "-25.6", "1.71", "0.927"],
    ["0.9", "20", "40.09", "1.44", "1.20", "59.04", "-40.09", "1.44", "1.20"],
    ["1", "30", "60", "0.86", "1.5", "90", "-60", "0.86", "1.5"],
]
TABLE_2_COLUMNS = ["theta1_deg", "theta2_deg", "px_m", "py_m"]

# Section 5.8 as stated: (key, description, stated value, unit).
PAPER_SECTION_5_8 = [
    ("delta_kinetic", "K_up(1) - K_down(1)", "243.02", "J"),
    ("delta_potential", "V_up(1) - V_down(1)", "82.95", "J"),
    ("elbow_up.tau_end.0", "tau1 at t = 1 s, elbow up", "446.33", "N m"),
    ("elbow_up.tau_max_abs.0", "max abs tau1, elbow up", "900", "N m"),
    ("elbow_down.tau_end.0", "tau1 at t = 1 s, elbow down", "395.18", "N m"),
    ("elbow_down.tau_max_abs.0", "max abs tau1, elbow down", "820", "N m"),
    ("elbow_up.tau_end.1", "tau2 at t = 1 s, elbow up", "127", "N m"),
    ("elbow_up.tau_max_abs.1", "max abs tau2, elbow up", "300", "N m"),
    ("elbow_down.tau_end.1", "tau2 at t = 1 s, elbow down", "319.65", "N m"),
    ("elbow_down.tau_max_abs.1", "max abs tau2, elbow down", "330", "N m"),
]


def printed_tolerance(text: str) -> float:
    """Half a unit of the last printed digit: what rounding to the printed precision allows."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0 ** (-decimals)


def classify(printed: str, computed: float) -> str:
    """Classify a printed value against the computed one.

    "ok" within rounding, "truncated" within one unit of the last digit, "sign" when only the sign is wrong (the
    magnitude is ok or truncated), otherwise "error".
    """
    value, tol = float(printed), printed_tolerance(printed) * (1 + 1e-9)
    diff = abs(value - computed)
    if diff <= tol:
        return "ok"
    if diff <= 2 * tol:
        return "truncated"
    if value * computed < 0 and abs(abs(value) - abs(computed)) <= 2 * tol:
        return "sign"
    return "error"


@dataclass(frozen=True)
class PostureRun:
    """One posture's motion sampled at ``t`` (N,): states (N, 2), ``p`` (N, 2), ``com`` (N, 2, 2), energies (N,)."""

    posture: str
    trajectory: JointPolynomials
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    p: np.ndarray
    com: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    tau: np.ndarray

    @property
    def power(self) -> np.ndarray:
        """Joint powers ``tau_i dq_i``, shape (N, 2), W."""
        return self.tau * self.dq


def run_posture(arm: TwoR, posture: str, trajectory: JointPolynomials, step: float) -> PostureRun:
    """Sample ``trajectory`` every ``step`` s and evaluate kinematics, energies and inverse dynamics."""
    count = int(round(trajectory.duration / step))
    t = np.linspace(0.0, trajectory.duration, count + 1)
    q, dq, ddq = trajectory.evaluate(t)
    return PostureRun(
        posture,
        trajectory,
        t,
        q,
        dq,
        ddq,
        arm.fk(q),
        arm.com_positions(q),
        arm.kinetic_energy(q, dq),
        arm.potential_energy(q),
        arm.inverse_dynamics(q, dq, ddq),
    )


def summarize(run: PostureRun) -> dict[str, Any]:
    """The figures of merit of one posture (SI): end torques, peak torques, energies, work, energy consumed."""
    return {
        "tau_end": run.tau[-1].tolist(),
        "tau_max_abs": np.abs(run.tau).max(axis=0).tolist(),
        "kinetic_energy_end": float(run.kinetic[-1]),
        "potential_energy_change": float(run.potential[-1] - run.potential[0]),
        "work": float(np.trapezoid(run.power.sum(axis=1), run.t)),
        "energy_consumed": float(np.trapezoid(np.abs(run.power).sum(axis=1), run.t)),
        "q_end": run.q[-1].tolist(),
        "p_end": run.p[-1].tolist(),
    }


def compare_postures(arm: TwoR, trajectories: dict[str, JointPolynomials], step: float) -> tuple[dict, dict]:
    """Both postures: ``(summary, runs)``. The summary has each posture, the deltas, and which costs less.

    The sampling is checked: every integral and maximum is recomputed at twice the step, and the largest
    relative change is reported as ``sampling.relative_change_at_double_step``.
    """
    runs = {p: run_posture(arm, p, trajectories[p], step) for p in POSTURES}
    coarse = {p: summarize(run_posture(arm, p, trajectories[p], 2 * step)) for p in POSTURES}
    summary: dict[str, Any] = {p: summarize(runs[p]) for p in POSTURES}
    change = 0.0
    for p in POSTURES:
        for key in ("work", "energy_consumed", "kinetic_energy_end", "tau_max_abs"):
            a, b = np.atleast_1d(summary[p][key]), np.atleast_1d(coarse[p][key])
            change = max(change, float(np.max(np.abs(a - b) / np.maximum(np.abs(a), 1e-12))))
    summary["delta_kinetic"] = summary["elbow_up"]["kinetic_energy_end"] - summary["elbow_down"]["kinetic_energy_end"]
    summary["delta_potential"] = float(runs["elbow_up"].potential[-1]) - float(runs["elbow_down"].potential[-1])
    cheaper = min(POSTURES, key=lambda p: summary[p]["energy_consumed"])
    summary["lower_energy_posture"] = cheaper
    summary["model"] = arm.parameters()
    summary["trajectory"] = {
        p: {
            "label": trajectories[p].label,
            "duration_s": trajectories[p].duration,
            "coeffs_rad": trajectories[p].coeffs.tolist(),
            "text": trajectories[p].describe(),
        }
        for p in POSTURES
    }
    summary["sampling"] = {
        "step_s": step,
        "samples": len(runs["elbow_up"].t),
        "integration": "trapezoidal rule on the sampled torques and velocities",
        "relative_change_at_double_step": change,
    }
    return summary, runs


def _lookup(summary: dict, key: str) -> float:
    node: Any = summary
    for part in key.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return float(node)


def section_5_8(summary: dict) -> list[dict[str, Any]]:
    """The paper's Section 5.8 figures beside the computed ones, each classified ok/truncated/error."""
    rows = []
    for key, what, stated, unit in PAPER_SECTION_5_8:
        computed = _lookup(summary, key)
        rows.append(
            {
                "quantity": what,
                "unit": unit,
                "paper": stated,
                "computed": computed,
                "difference": computed - float(stated),
                "status": classify(stated, computed),
            }
        )
    return rows


def table_2(arm: TwoR) -> list[dict[str, Any]]:
    """Table 2 recomputed from the Section 5.1 trajectories beside the printed values, each cell classified."""
    out = []
    for printed in PAPER_TABLE_2:
        t = float(printed[0])
        for k, posture in enumerate(("elbow_down", "elbow_up")):
            q, _, _ = paper_trajectory("section_5_1", posture).evaluate(np.array([t]))
            p = arm.fk(q)[0]
            computed = [float(np.degrees(q[0, 0])), float(np.degrees(q[0, 1])), float(p[0]), float(p[1])]
            for name, text, value in zip(TABLE_2_COLUMNS, printed[1 + 4 * k : 5 + 4 * k], computed):
                out.append(
                    {
                        "time_s": t,
                        "posture": posture,
                        "column": name,
                        "paper": text,
                        "computed": value,
                        "status": classify(text, value),
                    }
                )
    return out


# ------------------------------------------------------------------------------------------------ output
def _csv_bytes(header: list[str], rows: list[list[Any]]) -> bytes:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([f"{v:.10g}" if isinstance(v, float) else v for v in row])
    return buf.getvalue().encode()


def timeseries_csv(run: PostureRun) -> bytes:
    """Every sampled quantity of one posture as CSV (SI units in the column names)."""
    header = [
        "t_s",
        "theta1_rad",
        "theta2_rad",
        "dtheta1_rad_s",
        "dtheta2_rad_s",
        "ddtheta1_rad_s2",
        "ddtheta2_rad_s2",
        "px_m",
        "py_m",
        "com1_x_m",
        "com1_y_m",
        "com2_x_m",
        "com2_y_m",
        "kinetic_J",
        "potential_J",
        "tau1_Nm",
        "tau2_Nm",
        "power1_W",
        "power2_W",
    ]
    cols = [
        run.t,
        *run.q.T,
        *run.dq.T,
        *run.ddq.T,
        *run.p.T,
        run.com[:, 0, 0],
        run.com[:, 0, 1],
        run.com[:, 1, 0],
        run.com[:, 1, 1],
        run.kinetic,
        run.potential,
        *run.tau.T,
        *run.power.T,
    ]
    return _csv_bytes(header, [[float(c[i]) for c in cols] for i in range(len(run.t))])


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return buf.getvalue()


def figures(runs: dict[str, PostureRun], title: str) -> dict[str, bytes]:
    """The study's figures as PNG bytes, by file name."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
        ax.legend()
    fig.suptitle(f"Joint angles: {title}")
    fig.tight_layout()
    out["joint_angles.png"] = _png(fig)

    fig, ax = plt.subplots(figsize=(5.5, 5))
    for p, run in runs.items():
        style = "-" if p == "elbow_up" else "--"
        ax.plot(run.p[:, 0], run.p[:, 1], style, color=colors[p], label=f"{label[p]} end effector")
    ax.set(xlabel="x (m)", ylabel="y (m)", title=f"End-effector path: {title}", aspect="equal")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    out["end_effector_path.png"] = _png(fig)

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
    out["centres_of_mass.png"] = _png(fig)

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for p, run in runs.items():
        axes[0].plot(run.t, run.kinetic, color=colors[p], label=label[p])
        axes[1].plot(run.t, run.potential, color=colors[p], label=label[p])
    axes[0].set(xlabel="time t (s)", ylabel="kinetic energy K (J)", title="Kinetic energy (Figure 29)")
    axes[1].set(xlabel="time t (s)", ylabel="potential energy V (J)", title="Potential energy (Figure 30)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.suptitle(title)
    fig.tight_layout()
    out["energies.png"] = _png(fig)

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for p, run in runs.items():
        for j, ax in enumerate(axes):
            ax.plot(run.t, run.tau[:, j], color=colors[p], label=label[p])
    for j, ax in enumerate(axes):
        ax.set(
            xlabel="time t (s)", ylabel=f"joint torque τ{j + 1} (N m)", title=f"Joint torque {j + 1} (Figure {31 + j})"
        )
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.suptitle(title)
    fig.tight_layout()
    out["torques.png"] = _png(fig)
    return out


def animation_gif(arm: TwoR, runs: dict[str, PostureRun], frames: int = 41) -> bytes:
    """Both postures moving side by side, as GIF bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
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


def _fmt(x: float) -> str:
    return f"{x:.2f}"


def _summary_table(summary: dict) -> list[str]:
    up, down = summary["elbow_up"], summary["elbow_down"]
    rows = [
        ("tau1 at t end (N m)", up["tau_end"][0], down["tau_end"][0]),
        ("tau2 at t end (N m)", up["tau_end"][1], down["tau_end"][1]),
        ("max abs tau1 (N m)", up["tau_max_abs"][0], down["tau_max_abs"][0]),
        ("max abs tau2 (N m)", up["tau_max_abs"][1], down["tau_max_abs"][1]),
        ("kinetic energy at t end (J)", up["kinetic_energy_end"], down["kinetic_energy_end"]),
        ("potential energy change (J)", up["potential_energy_change"], down["potential_energy_change"]),
        ("work, integral of tau . dq (J)", up["work"], down["work"]),
        ("energy consumed, integral of sum abs(tau_i dq_i) (J)", up["energy_consumed"], down["energy_consumed"]),
    ]
    lines = ["| quantity | elbow up | elbow down |", "| --- | ---: | ---: |"]
    lines += [f"| {name} | {_fmt(a)} | {_fmt(b)} |" for name, a, b in rows]
    lines.append(f"| K_up - K_down at t end (J) | {_fmt(summary['delta_kinetic'])} | |")
    lines.append(f"| V_up - V_down at t end (J) | {_fmt(summary['delta_potential'])} | |")
    return lines


def _conclusion(summary: dict) -> str:
    up, down = summary["elbow_up"]["energy_consumed"], summary["elbow_down"]["energy_consumed"]
    cheaper = summary["lower_energy_posture"].replace("_", " ")
    return (
        f"**{cheaper}** costs less energy: {min(up, down):.1f} J against {max(up, down):.1f} J consumed "
        f"({100 * (max(up, down) - min(up, down)) / max(up, down):.0f} % less)."
    )


def _study_section(name: str, summary: dict, figure_names: list[str]) -> list[str]:
    lines = [f"## {name}", ""]
    for p in POSTURES:
        lines.append(f"- {p.replace('_', ' ')}: " + "; ".join(summary["trajectory"][p]["text"]))
    m = summary["model"]
    lines += [
        "- arm: " + ", ".join(f"{k} = {v:g}" for k, v in m.items()),
        "",
        *_summary_table(summary),
        "",
        _conclusion(summary),
        "",
    ]
    lines += [f"![{f}]({f})" for f in figure_names]
    lines.append("")
    return lines


def _html(markdown_lines: list[str], images: dict[str, bytes]) -> str:
    """A self-contained HTML page from the report's Markdown subset (headings, tables, lists, images)."""
    import html

    def inline(text: str) -> str:
        out = html.escape(text)
        parts = out.split("**")
        return "".join(f"<b>{s}</b>" if i % 2 else s for i, s in enumerate(parts))

    body: list[str] = []
    in_table = in_list = False
    for line in markdown_lines:
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if set("".join(cells)) <= set("-: "):
                continue
            if not in_table:
                body.append("<table>")
                in_table = True
                body.append("<tr>" + "".join(f"<th>{inline(c)}</th>" for c in cells) + "</tr>")
                continue
            body.append("<tr>" + "".join(f"<td>{inline(c)}</td>" for c in cells) + "</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        if line.startswith("- "):
            if not in_list:
                body.append("<ul>")
                in_list = True
            body.append(f"<li>{inline(line[2:])}</li>")
            continue
        if in_list:
            body.append("</ul>")
            in_list = False
        if line.startswith("!["):
            src = line[line.index("(") + 1 : -1]
            data = images.get(src)
            if data is not None:
                kind = "gif" if src.endswith(".gif") else "png"
                b64 = base64.b64encode(data).decode()
                body.append(f'<p><img alt="{html.escape(src)}" src="data:image/{kind};base64,{b64}"></p>')
        elif line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            body.append(f"<h{level}>{inline(line[level:].strip())}</h{level}>")
        elif line.strip():
            body.append(f"<p>{inline(line)}</p>")
    if in_table:
        body.append("</table>")
    if in_list:
        body.append("</ul>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse}"
        "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}img{max-width:100%}"
    )
    return (
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>twor-sym: the paper's study</title>"
        f"<style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )


# ------------------------------------------------------------------------------------------------ command
def add_paper_options(parser: argparse.ArgumentParser) -> None:
    """Options of ``twor-sym paper``."""
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory (created if missing)")
    parser.add_argument(
        "--step", type=float, default=1e-3, metavar="S", help="sampling step of the trajectories, s (default 0.001)"
    )
    parser.add_argument(
        "--trajectory",
        metavar="FILE",
        help="run the study on your own joint polynomials: a JSON file "
        '{"duration": 1.0, "elbow_up": [[theta1 coeffs], [theta2 coeffs]], "elbow_down": ...}, '
        "ascending powers of t, in rad (or deg with --deg)",
    )
    parser.add_argument("--deg", action="store_true", help="the --trajectory coefficients are in degrees")
    parser.add_argument(
        "--target",
        nargs=2,
        type=float,
        metavar=("X", "Y"),
        help="run the study on a quintic rest-to-rest move to this point (m) for each elbow",
    )
    parser.add_argument(
        "--start",
        nargs=2,
        type=float,
        metavar=("X", "Y"),
        default=list(HOME),
        help="start point of the --target move, m (default: the home position 2 0)",
    )
    parser.add_argument(
        "--duration", type=float, default=1.0, metavar="S", help="duration of the --target move, s (default 1)"
    )
    parser.add_argument("--no-animation", action="store_true", help="skip the GIF animation")


def _load_trajectory_file(path: str, degrees: bool) -> dict[str, JointPolynomials]:
    try:
        spec = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"--trajectory {path}: cannot read a JSON trajectory file: {exc}") from None
    if not isinstance(spec, dict) or not all(p in spec for p in POSTURES):
        raise ValueError(f"--trajectory {path}: needs keys 'elbow_up' and 'elbow_down', each [[theta1], [theta2]]")
    duration = float(spec.get("duration", 1.0))
    make = JointPolynomials.from_degrees if degrees else JointPolynomials
    out = {}
    for p in POSTURES:
        coeffs = spec[p]
        if not (isinstance(coeffs, list) and len(coeffs) == 2 and all(isinstance(r, list) for r in coeffs)):
            raise ValueError(f"--trajectory {path}: '{p}' must be [[theta1 coefficients], [theta2 coefficients]]")
        width = max(len(r) for r in coeffs)
        padded = [list(r) + [0.0] * (width - len(r)) for r in coeffs]
        out[p] = make(np.array(padded, dtype=float), duration, f"{Path(path).name} {p}")
    return out


def target_trajectories(arm: TwoR, start: Any, target: Any, duration: float) -> dict[str, JointPolynomials]:
    """Quintic rest-to-rest moves between two points for each elbow (inverse kinematics at both ends)."""
    out = {}
    for p in POSTURES:
        elbow = p.split("_")[1]
        q0, q1 = arm.ik(start, elbow), arm.ik(target, elbow)
        out[p] = quintic_rest_to_rest(q0, q1, duration, f"quintic {tuple(start)} -> {tuple(target)} m, {elbow}")
    return out


def _study(
    arm: TwoR,
    trajs: dict[str, JointPolynomials],
    step: float,
    prefix: str,
    title: str,
    heading: str,
    files: dict[str, bytes],
    lines: list[str],
) -> tuple[dict[str, Any], dict[str, PostureRun]]:
    """Compare both postures along ``trajs``, adding to ``files`` and ``lines``.

    Its figures and time series go into ``files`` under names starting with ``prefix``, its report section into
    ``lines``.
    """
    summary, runs = compare_postures(arm, trajs, step)
    pictures = {f"{prefix}{k}": v for k, v in figures(runs, title).items()}
    files.update(pictures)
    for p in POSTURES:
        files[f"timeseries_{prefix}{p}.csv"] = timeseries_csv(runs[p])
    lines += _study_section(heading, summary, list(pictures))
    return summary, runs


def run_paper_study(args: argparse.Namespace) -> dict[str, Any]:
    """Run the study and write every output into ``args.out``; returns the summary."""
    from twor_sym.cli import _paper_arm

    if not np.isfinite(args.step) or not 0 < args.step <= 0.05:
        raise ValueError(f"--step {args.step} must be in (0, 0.05] s")
    out = Path(args.out)
    arm = _paper_arm(args)
    files: dict[str, bytes] = {}
    lines: list[str] = ["# twor-sym: elbow up against elbow down", ""]
    custom = args.trajectory is not None or args.target is not None
    if args.trajectory is not None and args.target is not None:
        raise ValueError("give --trajectory or --target, not both")
    if args.deg and args.trajectory is None:
        raise ValueError("--deg applies to the --trajectory coefficients only")

    if custom:
        trajs = (
            _load_trajectory_file(args.trajectory, args.deg)
            if args.trajectory
            else target_trajectories(arm, args.start, args.target, args.duration)
        )
        summary, runs = _study(arm, trajs, args.step, "", "your trajectory", "Your study", files, lines)
    else:
        trajs = {p: paper_trajectory("section_5_1", p) for p in POSTURES}
        lines += [
            "The paper's study (Section 5): the planar 2-R arm moves from the home position (2, 0) to (0.86, 1.5) "
            "in 1 s along the polynomial trajectories of Section 5.1, with elbow up and with elbow down.",
            "",
        ]
        summary, runs = _study(
            arm,
            trajs,
            args.step,
            "",
            "the paper's Section 5.1 trajectories",
            "The paper's study (Section 5.1)",
            files,
            lines,
        )
        rows58 = section_5_8(summary)
        summary["paper_section_5_8"] = rows58
        rows2 = table_2(arm)
        lines += [
            "## Section 5.8: the paper's figures beside the computed ones",
            "",
            "| quantity | paper | computed | difference | status |",
            "| --- | ---: | ---: | ---: | --- |",
        ]
        lines += [
            f"| {r['quantity']} ({r['unit']}) | {r['paper']} | {r['computed']:.2f} | {r['difference']:+.2f} | "
            f"{r['status']} |"
            for r in rows58
        ]
        lines += [
            "",
            "Status: ok = equal within the paper's printed rounding; truncated = within one unit of its "
            "last digit; sign = the magnitude agrees but the sign is wrong; error = beyond that.",
            "",
        ]
        found = [r for r in rows58 if r["status"] not in ("ok", "truncated")]
        lines += [
            "Discrepancies found in Section 5.8: "
            + "; ".join(
                f"{r['quantity']}: the paper says {r['paper']} {r['unit']}, the model gives {r['computed']:.2f}"
                + (" (sign)" if r["status"] == "sign" else "")
                for r in found
            )
            + ".",
            "",
        ]
        files["section_5_8.csv"] = _csv_bytes(
            ["quantity", "unit", "paper", "computed", "difference", "status"], [list(r.values()) for r in rows58]
        )
        files["table2.csv"] = _csv_bytes(
            ["time_s", "posture", "column", "paper", "computed", "status"], [list(r.values()) for r in rows2]
        )
        bad = [r for r in rows2 if r["status"] != "ok"]
        lines += [
            "## Table 2 recomputed",
            "",
            f"{len(rows2)} cells; {sum(r['status'] == 'truncated' for r in rows2)} differ by up to one unit "
            f"of the last printed digit (truncated, not rounded), "
            f"{sum(r['status'] == 'error' for r in rows2)} are errors:",
            "",
            "| t (s) | posture | column | paper | computed | status |",
            "| ---: | --- | --- | ---: | ---: | --- |",
        ]
        lines += [
            f"| {r['time_s']:g} | {r['posture']} | {r['column']} | {r['paper']} | {r['computed']:.4f} | {r['status']} |"
            for r in bad
        ]
        lines += ["", "All cells are in table2.csv.", ""]
        extensions: dict[str, Any] = {}
        # Beyond the paper: the SolidWorks link, and the Appendix trajectories.
        sw = dict(arm.parameters())
        for i in (1, 2):
            sw[f"m{i}"], sw[f"lc{i}"], sw[f"I{i}"] = SOLIDWORKS_LINK["m"], SOLIDWORKS_LINK["lc"], SOLIDWORKS_LINK["I"]
        sw_summary, _ = _study(
            TwoR(**sw),
            trajs,
            args.step,
            "solidworks_",
            "SolidWorks link (Figure 5)",
            "Beyond the paper: the SolidWorks link of Figure 5",
            files,
            lines,
        )
        extensions["solidworks_link"] = sw_summary
        lines += [
            "Change from the point-mass model (SolidWorks link minus point masses):",
            "",
            "| quantity | elbow up | elbow down |",
            "| --- | ---: | ---: |",
        ]
        for key, name in (("energy_consumed", "energy consumed (J)"), ("kinetic_energy_end", "K at t end (J)")):
            lines.append(
                f"| {name} | {sw_summary['elbow_up'][key] - summary['elbow_up'][key]:+.2f} | "
                f"{sw_summary['elbow_down'][key] - summary['elbow_down'][key]:+.2f} |"
            )
        for j in (0, 1):
            lines.append(
                f"| max abs tau{j + 1} (N m) | "
                f"{sw_summary['elbow_up']['tau_max_abs'][j] - summary['elbow_up']['tau_max_abs'][j]:+.2f} | "
                f"{sw_summary['elbow_down']['tau_max_abs'][j] - summary['elbow_down']['tau_max_abs'][j]:+.2f} |"
            )
        holds = sw_summary["lower_energy_posture"] == summary["lower_energy_posture"]
        lines += ["", f"The conclusion {'holds' if holds else 'does not hold'} with the SolidWorks link.", ""]
        app = {p: paper_trajectory("appendix", p) for p in POSTURES}
        app_summary, _ = _study(
            arm,
            app,
            args.step,
            "appendix_",
            "the Appendix trajectories",
            "Beyond the paper: the Appendix trajectories",
            files,
            lines,
        )
        extensions["appendix"] = app_summary
        same = app_summary["lower_energy_posture"] == summary["lower_energy_posture"]
        lines += [
            (
                "The Appendix pair reaches the same target by different paths; here the conclusion "
                + (
                    "holds."
                    if same
                    else "reverses: the cheaper posture depends on the trajectory, not on the "
                    "elbow alone (the Appendix elbow-down motion ends at high speed, its t^10 term)."
                )
            ),
            "",
        ]
        quintic = target_trajectories(arm, HOME, TARGET, 1.0)
        extensions["quintic_rest_to_rest"], _ = _study(
            arm,
            quintic,
            args.step,
            "quintic_",
            "quintic rest-to-rest moves",
            "Beyond the paper: a rest-to-rest quintic move to the same target, each elbow",
            files,
            lines,
        )
        summary["extensions"] = extensions
    if not args.no_animation:
        files["animation.gif"] = animation_gif(arm, runs)
        lines += ["## Animation", "", "![animation](animation.gif)", ""]
    lines += [
        f"Sampling: every {args.step:g} s ({summary['sampling']['samples']} samples); integrals by the "
        f"trapezoidal rule; at twice the step every figure changes by at most "
        f"{summary['sampling']['relative_change_at_double_step']:.1e} (relative).",
        "",
        "Time series behind every figure: " + ", ".join(sorted(f for f in files if f.endswith(".csv"))) + ".",
    ]
    files["summary.json"] = (json.dumps(summary, indent=2, sort_keys=True) + "\n").encode()
    files["report.md"] = ("\n".join(lines) + "\n").encode()
    files["report.html"] = _html(lines, files).encode()
    for name, data in sorted(files.items()):
        write_atomic(out / name, data)
    print(f"wrote {len(files)} files to {out}/ (open report.html); {_conclusion(summary)}")
    return summary
