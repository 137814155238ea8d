"""Figures a reader can use: units on every axis, legends off the data, and a scale that shows the curves being
compared (clipped, and saying so, where a spike would flatten them)."""

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("matplotlib", reason="the figures need matplotlib: pip install '.[paper]'")

import twor_sym._plotting as plotting  # noqa: E402
from twor_sym import TwoR  # noqa: E402
from twor_sym.cli import main  # noqa: E402


@pytest.fixture
def captured(monkeypatch):
    """Every figure drawn, kept open instead of turned into PNG bytes."""
    figures = []

    def keep(fig, dpi=110):
        figures.append(fig)
        return b"\x89PNG\r\n\x1a\n"

    monkeypatch.setattr(plotting, "png", keep)
    import twor_sym.paper.figures as paper_figures

    monkeypatch.setattr(paper_figures, "png", keep)
    yield figures
    import matplotlib.pyplot as plt

    for fig in figures:
        plt.close(fig)


def _overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _check(fig) -> None:
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    plots = [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and (ax.lines or ax.collections)]
    assert plots
    for ax in plots:
        assert "(" in ax.get_ylabel() and ")" in ax.get_ylabel() or ax.get_ylabel() == "", ax.get_ylabel()
    # every row has a y label with its unit, every column's bottom plot an x label with its unit
    rows = {}
    for ax in plots:
        rows.setdefault(round(ax.get_position().y0, 3), []).append(ax)
    for row in rows.values():
        assert any("(" in ax.get_ylabel() for ax in row), [ax.get_title() for ax in row]
    bottom = min(rows)
    assert all("(" in ax.get_xlabel() for ax in rows[bottom]), [ax.get_xlabel() for ax in rows[bottom]]
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in plots:
            assert not _overlaps(box, ax.get_window_extent(renderer)), f"a legend covers {ax.get_title()!r}"


def test_the_papers_figures(captured):
    from twor_sym.paper.figures import figures
    from twor_sym.paper.run import run_paper_study

    study = run_paper_study(TwoR(), step=0.01)
    figures(study.main.runs, "test")
    assert len(captured) == 5
    for fig in captured:
        _check(fig)


def test_the_identification_figure_names_torque_and_force_units(captured):
    from twor_sym.identify.run import _figure

    t = np.linspace(0, 1, 50)
    fit = SimpleNamespace(t=t, measured=np.sin(np.outer(t, [1, 2, 3])), predicted=np.cos(np.outer(t, [1, 2, 3])))
    _figure({"identification": fit, "validation": fit}, ("revolute", "revolute", "prismatic"))
    (fig,) = captured
    _check(fig)
    labels = [ax.get_ylabel() for ax in fig.axes[::2]]
    assert labels == ["torque 1 (N m)", "torque 2 (N m)", "force 3 (N)"]


def test_the_plan_and_map_figures(captured, tmp_path, capsys):
    out = tmp_path / "plan"
    assert main(["plan", "--target", "1", "1", "--objective", "effort", "--out", str(out), "--quiet"]) == 0
    assert main(["map", "--points", "2", "--objective", "effort", "--out", str(tmp_path / "map"), "--quiet"]) == 0
    capsys.readouterr()
    assert len(captured) == 2
    for fig in captured:
        _check(fig)


def test_a_spike_is_clipped_and_said_and_a_smooth_curve_is_not(captured):
    import matplotlib.pyplot as plt

    t = np.linspace(0, 1, 1001)
    bulk = 100 * np.sin(2 * np.pi * t)
    spiky = bulk.copy()
    spiky[:5] = 17_000.0  # a kick at the start, as a positive-work optimum has
    fig, ax = plt.subplots()
    ax.plot(t, spiky)
    ax.plot(t, bulk)
    plotting.clip_spikes(ax, [spiky, bulk], "N m")
    lo, hi = ax.get_ylim()
    assert hi == pytest.approx(1.15 * np.percentile(np.abs(spiky), 98)) and lo == -hi
    assert 100 < hi < 200
    (note,) = ax.texts
    assert note.get_text() == f"clipped at ±{hi:.3g} N m; peaks reach 1.7e+04 N m"
    fig2, ax2 = plt.subplots()
    ax2.plot(t, bulk)
    before = ax2.get_ylim()
    plotting.clip_spikes(ax2, [bulk], "N m")
    assert ax2.get_ylim() == before and not ax2.texts
    plt.close(fig)
    plt.close(fig2)


class _SpikyPlan:
    """A plan-like motion whose torques kick at the start and catch at the end, as a positive-work optimum does."""

    duration, objective, cost = 1.0, "positive-work", 426.1

    def __call__(self, t):
        q = np.column_stack([t, -t])
        dq = np.ones_like(q)
        tau = np.column_stack([100 * np.sin(2 * np.pi * t), 50 * np.cos(2 * np.pi * t)])
        tau[t < 0.005] = 17_000.0
        tau[t > 0.995] = -17_000.0
        return q, dq, np.zeros_like(q), tau


def test_the_plan_figure_clips_the_kick_and_the_catch_and_says_so(captured):
    from twor_sym.plan.report import plan_figure

    result = SimpleNamespace(plan=_SpikyPlan(), reference_motions={})
    plan_figure({"up": result}, TwoR())
    (fig,) = captured
    _check(fig)
    torque, power = fig.axes[1], fig.axes[2]
    for ax, unit in ((torque, "N m"), (power, "W")):
        (note,) = ax.texts
        assert note.get_text().startswith("clipped at ±") and note.get_text().endswith(f"peaks reach 1.7e+04 {unit}")
        assert ax.get_ylim()[1] < 200  # the bulk (100 N m, 100 W) fills the plot
    assert not fig.axes[0].texts  # the joint angles are not clipped
