"""Matplotlib for the reports' figures: imported only when a figure is drawn, with an error naming the extra."""

from __future__ import annotations

import io
from typing import Any


def pyplot(command: str, extra: str, pillow: bool = False) -> Any:
    """Matplotlib's pyplot on the Agg backend, or an ``ImportError`` naming ``extra`` (and Pillow if needed)."""
    try:
        import matplotlib

        if pillow:
            import PIL  # noqa: F401 - an animation needs it; say so now rather than after the figures
    except ImportError as exc:
        libraries = "matplotlib and Pillow" if pillow else "matplotlib"
        raise ImportError(
            f"twor-sym {command} draws its figures with {libraries} ({exc.name} is missing): "
            f"pip install 'twor-sym[{extra}]'"
        ) from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def png(fig: Any, dpi: int = 110) -> bytes:
    """The figure as PNG bytes; the figure is closed."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return buf.getvalue()


def legend_below(fig: Any, axes: Any, columns: int = 4) -> None:
    """One legend for ``axes`` (their distinct labels, in order), below every plot, so that it covers no data.

    The figure is laid out (``tight_layout``) to leave the legend its room.
    """
    import numpy as np

    handles: dict[str, Any] = {}
    for ax in np.ravel(axes):
        for handle, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, handle)
    rows = -(-len(handles) // columns)
    fig.tight_layout(rect=(0, 0.045 * rows + 0.02, 1, 1))
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=columns, fontsize=8, frameon=False)


def clip_spikes(ax: Any, curves: Any, unit: str, quantile: float = 98.0, factor: float = 2.0) -> None:
    """Scale ``ax`` to the bulk of ``curves`` when a few spikes would flatten them, and say so on the plot.

    The limit is 1.15 times the largest ``quantile``-th percentile of |y| over the curves; it is applied only when
    some curve peaks above ``factor`` times it, and the axes then name the clipping and the true peak.
    """
    import numpy as np

    values = [np.abs(np.asarray(c, dtype=float)).ravel() for c in curves]
    values = [v[np.isfinite(v)] for v in values if v.size]
    if not values:
        return
    bulk = 1.15 * max(float(np.percentile(v, quantile)) for v in values)
    peak = max(float(v.max()) for v in values)
    if bulk > 0 and peak > factor * bulk:
        ax.set_ylim(-bulk, bulk)
        ax.text(
            0.01, 0.98, f"clipped at ±{bulk:.3g} {unit}; peaks reach {peak:.3g} {unit}",
            transform=ax.transAxes, va="top", fontsize=7, color="0.3",
        )  # fmt: skip
