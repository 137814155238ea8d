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
