"""The files of ``twor-sym paper``: time series and tables as CSV, figures, and the report from Jinja2 templates.

``report.md`` and the self-contained ``report.html`` are rendered from ``twor_sym/templates/`` (Jinja2, in the
``paper`` extra) from the same ``PaperStudy``; nothing converts one into the other.
"""

from __future__ import annotations

import base64
import csv
import io
import json
from pathlib import Path
from typing import Any

from twor_sym._io import write_directory
from twor_sym.paper.data import POSTURES
from twor_sym.paper.run import PaperStudy
from twor_sym.paper.study import PostureRun

POSTURE_NAMES = {"elbow_up": "elbow up", "elbow_down": "elbow down"}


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


def _environment() -> Any:
    from twor_sym._templates import environment

    env = environment("paper")
    env.filters["posture"] = lambda p: POSTURE_NAMES[p]
    return env


def _rows(c: Any) -> list[tuple[str, float, float]]:
    """The summary table of one comparison: (quantity, elbow up, elbow down)."""
    up, down = c.elbow_up, c.elbow_down
    return [
        ("tau1 at t end (N m)", up.tau_end[0], down.tau_end[0]),
        ("tau2 at t end (N m)", up.tau_end[1], down.tau_end[1]),
        ("max abs tau1 (N m)", up.tau_max_abs[0], down.tau_max_abs[0]),
        ("max abs tau2 (N m)", up.tau_max_abs[1], down.tau_max_abs[1]),
        ("kinetic energy at t end (J)", up.kinetic_energy_end, down.kinetic_energy_end),
        ("potential energy change (J)", up.potential_energy_change, down.potential_energy_change),
        ("work, integral of tau . dq (J)", up.work, down.work),
        ("energy consumed, integral of sum abs(tau_i dq_i) (J)", up.energy_consumed, down.energy_consumed),
    ]


def conclusion(c: Any) -> str:
    """One sentence: which posture costs less energy, and by how much."""
    up, down = c.elbow_up.energy_consumed, c.elbow_down.energy_consumed
    if max(up, down) == 0:
        return "neither posture consumes energy: the arm does not move."
    return (
        f"{POSTURE_NAMES[c.lower_energy_posture]} costs less energy: {min(up, down):.1f} J against "
        f"{max(up, down):.1f} J consumed ({100 * (max(up, down) - min(up, down)) / max(up, down):.0f} % less)."
    )


def render_files(study: PaperStudy, animation: bool = True) -> dict[str, bytes]:
    """Every output file of the study, by name."""
    from twor_sym.paper.figures import animation_gif, figures
    from twor_sym.view import view_html

    files: dict[str, bytes] = {}
    pictures: dict[str, list[str]] = {}
    for section in study.sections:
        drawn = {f"{section.prefix}{k}": v for k, v in figures(section.runs, section.title).items()}
        files.update(drawn)
        pictures[section.key] = list(drawn)
        for p in POSTURES:
            files[f"timeseries_{section.prefix}{p}.csv"] = timeseries_csv(section.runs[p])
    if study.section_5_8 is not None:
        files["section_5_8.csv"] = _csv_bytes(
            ["quantity", "unit", "paper", "computed", "difference", "status"],
            [list(vars(r).values()) for r in study.section_5_8],
        )
    if study.table_2 is not None:
        files["table2.csv"] = _csv_bytes(
            ["time_s", "posture", "column", "paper", "computed", "status"],
            [list(vars(r).values()) for r in study.table_2],
        )
    if animation:
        files["animation.gif"] = animation_gif(study.arm, study.main.runs)
    try:
        summary = json.dumps(study.summary(), indent=2, sort_keys=True, allow_nan=False)
    except ValueError:
        raise FloatingPointError("the study produced a result that is not finite; nothing was written") from None
    files["summary.json"] = (summary + "\n").encode()
    files["view.html"] = view_html(
        study.arm, {f"elbow {p.split('_')[-1]}": (run.t, run.q) for p, run in study.main.runs.items()}
    ).encode()
    env = _environment()
    context = {
        "study": study,
        "pictures": pictures,
        "animation": animation,
        "rows": _rows,
        "conclusion": conclusion,
        "postures": POSTURES,
        "csv_files": sorted(f for f in files if f.endswith(".csv")),
        "bad_cells": [r for r in study.table_2 or [] if r.status != "ok"],
        "discrepancies": [r for r in study.section_5_8 or [] if r.status not in ("ok", "truncated")],
        "holds": {
            s.key: s.comparison.lower_energy_posture == study.main.comparison.lower_energy_posture
            for s in study.extensions
        },
        "delta": _delta(study),
    }
    files["report.md"] = env.get_template("report.md.jinja").render(**context).encode()
    images = {name: _data_uri(name, data) for name, data in files.items() if name.endswith((".png", ".gif"))}
    files["report.html"] = env.get_template("report.html.jinja").render(images=images, **context).encode()
    return files


def _delta(study: PaperStudy) -> list[tuple[str, float, float]]:
    """The SolidWorks link minus the point masses, for the report."""
    sw = next((s for s in study.extensions if s.key == "solidworks_link"), None)
    if sw is None:
        return []
    a, b = sw.comparison, study.main.comparison
    out = [
        (
            name,
            getattr(a.elbow_up, key) - getattr(b.elbow_up, key),
            getattr(a.elbow_down, key) - getattr(b.elbow_down, key),
        )
        for key, name in (("energy_consumed", "energy consumed (J)"), ("kinetic_energy_end", "K at t end (J)"))
    ]
    for j in (0, 1):
        out.append(
            (
                f"max abs tau{j + 1} (N m)",
                a.elbow_up.tau_max_abs[j] - b.elbow_up.tau_max_abs[j],
                a.elbow_down.tau_max_abs[j] - b.elbow_down.tau_max_abs[j],
            )
        )
    return out


def _data_uri(name: str, data: bytes) -> str:
    kind = "gif" if name.endswith(".gif") else "png"
    return f"data:image/{kind};base64,{base64.b64encode(data).decode()}"


def write_paper_study(study: PaperStudy, out: Path, animation: bool = True) -> list[str]:
    """Write the study's files into ``out`` (the directory is replaced whole); returns the file names."""
    files = render_files(study, animation=animation)
    write_directory(files, out)
    return sorted(files)
