"""Access to the generated code: the NumPy module, the CasADi Functions, and the C source files.

The runtime never imports SymPy or ``derive/``; everything here comes from ``twor_sym._generated``, which
``make derive`` writes (the directory ``generated/`` of the source tree).
"""

from __future__ import annotations

import functools
import importlib
import warnings
from importlib import resources
from pathlib import Path
from types import ModuleType
from typing import Any

from twor_sym._generated import twor_numpy as _twor_numpy

MODEL = "twor"
PARAM_NAMES: tuple[str, ...] = tuple(_twor_numpy.PARAM_NAMES)
DEFAULT_PARAMS: dict[str, float] = dict(_twor_numpy.DEFAULT_PARAMS)
FUNCTIONS: tuple[str, ...] = tuple(_twor_numpy.FUNCTIONS)


_FAST_WARNED = False


class NotCompiled:
    """Stands in for the compiled module when it is not built: every function declines (``NotImplemented``)."""

    def __getattr__(self, name: str) -> Any:
        return lambda *args: NotImplemented


def fast_module(model: str = MODEL, warn: bool = True) -> ModuleType | None:
    """The compiled extension of ``model`` (the generated C, built at install), or ``None`` if it is not built.

    Without it every function runs on the NumPy path, which is correct but slower; that is said once, as a
    ``RuntimeWarning``, when ``warn`` is true.
    """
    global _FAST_WARNED
    try:
        return importlib.import_module(f"twor_sym._fast_{model}")
    except ImportError as exc:
        if warn and not _FAST_WARNED:
            _FAST_WARNED = True
            warnings.warn(
                f"twor-sym: the compiled extension twor_sym._fast_{model} is not available ({exc}); using the "
                "NumPy path, which gives the same results more slowly. Reinstall with a C compiler to build it.",
                RuntimeWarning,
                stacklevel=3,
            )
        return None


def numpy_module(model: str = MODEL) -> ModuleType:
    """The generated NumPy module of ``model``."""
    return importlib.import_module(f"twor_sym._generated.{model}_numpy")


@functools.cache
def casadi_function(name: str, model: str = MODEL) -> Any:
    """The generated ``casadi.Function`` called ``name`` (named inputs ``q, dq, ... , params``), built once.

    >>> f = casadi_function("inverse_dynamics")
    >>> f.name_in(), f.name_out()
    (['q', 'dq', 'ddq', 'params'], ['tau'])
    """
    module = importlib.import_module(f"twor_sym._generated.{model}_casadi")
    if name not in module.BUILDERS:
        raise ValueError(f"unknown function {name!r}; allowed: {', '.join(module.BUILDERS)}")
    return module.build(name)


def c_sources(model: str = MODEL) -> tuple[Path, Path]:
    """Paths of the generated C source and header of ``model``."""
    root = resources.files("twor_sym._generated")
    return Path(str(root / f"{model}.c")), Path(str(root / f"{model}.h"))


def latex_files(model: str = MODEL) -> tuple[Path, Path]:
    """Paths of the generated LaTeX equation fragments and the standalone document of ``model``."""
    root = resources.files("twor_sym._generated") / "latex"
    return Path(str(root / f"{model}_equations.tex")), Path(str(root / f"{model}_document.tex"))
