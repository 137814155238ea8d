"""The Jinja2 environment of the runtime's reports (``twor_sym/templates/``).

Jinja2 is in the paper and verify extras and is imported only when a report is rendered.
"""

from __future__ import annotations

from typing import Any


def environment(extra: str) -> Any:
    """The environment; a missing Jinja2 is an ``ImportError`` naming ``extra``, the extra that brings it."""
    try:
        import jinja2
    except ImportError:
        raise ImportError(f"twor-sym renders this report with Jinja2: pip install 'twor-sym[{extra}]'") from None
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("twor_sym", "templates"),
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
        autoescape=jinja2.select_autoescape(["html"]),
    )
    env.filters["f2"] = lambda x: f"{x:.2f}"
    return env
