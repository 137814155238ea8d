"""The solver options a user gives ``plan_motion``: frozen into the key of the cached transcription, and back.

CasADi's options nest (``"jit_options": {"flags": ["-O1"]}``), so a plain ``tuple(options.items())`` cannot be
hashed; each dict and list is frozen into a tagged tuple, and thawed into the same dict and lists for CasADi.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from twor_sym.errors import InvalidArgumentError

Frozen = tuple[tuple[str, Any], ...]
LEAVES = (bool, int, float, str)  # what CasADi's options hold, besides dicts and lists of them


def _freeze(where: str, value: Any) -> Any:
    if isinstance(value, dict):
        return ("dict", freeze_options(value, where))
    if isinstance(value, (list, tuple)):
        return ("list", tuple(_freeze(f"{where}[{i}]", v) for i, v in enumerate(value)))
    if isinstance(value, np.generic) and value.ndim == 0:  # a NumPy scalar (np.int64(5)) as the Python number
        value = value.item()
    if value is None or not isinstance(value, LEAVES):
        raise InvalidArgumentError(
            f"{where} = {value!r}: an option's value must be a number, a string, a bool, or a list or dict of them"
        )
    return ("value", value)


def _thaw(value: Any) -> Any:
    kind, content = value
    if kind == "dict":
        return thaw_options(content)
    if kind == "list":
        return [_thaw(v) for v in content]
    return content


def freeze_options(options: Any, where: str = "ipopt_options") -> Frozen:
    """``options`` (a dict with string keys, or None) as a hashable, sorted tuple; ``ValueError`` names a bad one."""
    if options is None:
        return ()
    if not isinstance(options, dict):
        raise InvalidArgumentError(f"{where} must be a dict of solver options, got {type(options).__name__}")
    for key in options:
        if not isinstance(key, str):
            raise InvalidArgumentError(f"{where}: option names must be strings, got {key!r}")
    return tuple(sorted((key, _freeze(f"{where}[{key!r}]", value)) for key, value in options.items()))


def thaw_options(frozen: Frozen) -> dict[str, Any]:
    """The dict that ``freeze_options`` froze."""
    return {key: _thaw(value) for key, value in frozen}
