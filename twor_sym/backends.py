"""Access to the generated code of a model: its NumPy module, CasADi Functions, compiled extension and metadata.

The runtime never imports SymPy or ``derive/``. A shipped model's code comes from ``twor_sym._generated``
(the directory ``generated/`` of the source tree, written by ``make derive``); a user's arm from the directory
that ``twor-sym derive ARM.toml --out DIR`` wrote (``GeneratedModel.from_directory``).
"""

from __future__ import annotations

import functools
import importlib
import importlib.machinery
import importlib.util
import sys
import sysconfig
import warnings
from importlib import resources
from pathlib import Path
from types import ModuleType
from typing import Any

try:
    from twor_sym._generated import twor_numpy as _twor_numpy
except ModuleNotFoundError as _exc:  # pragma: no cover - depends on how the package was installed
    raise ImportError(
        "twor_sym._generated is missing: this twor_sym is the source folder, not an installed package. Run "
        "`make setup` (an editable install) or `pip install -e .`, or run Python outside the repository root."
    ) from _exc

MODEL = "twor"
PARAM_NAMES: tuple[str, ...] = tuple(_twor_numpy.PARAM_NAMES)
DEFAULT_PARAMS: dict[str, float] = dict(_twor_numpy.DEFAULT_PARAMS)

_FAST_WARNED: set[str] = set()


class NotCompiled:
    """Stands in for the compiled module when it is not built: every function declines (``NotImplemented``)."""

    def __getattr__(self, name: str) -> Any:
        return lambda *args: NotImplemented


def _warn_not_compiled(model: str, reason: str) -> None:
    if model in _FAST_WARNED:
        return
    _FAST_WARNED.add(model)
    warnings.warn(
        f"twor-sym: the compiled extension of {model} is not available ({reason}); using the NumPy path, which "
        "gives the same results more slowly. Reinstall (or re-derive) with a C compiler to build it.",
        RuntimeWarning,
        stacklevel=4,
    )


def fast_module(model: str = MODEL, warn: bool = True) -> ModuleType | None:
    """The compiled extension of shipped ``model`` (the generated C, built at install), or ``None``.

    Without it every function runs on the NumPy path, which is correct but slower; that is said once per model,
    as a ``RuntimeWarning``, when ``warn`` is true.
    """
    try:
        return importlib.import_module(f"twor_sym._fast_{model}")
    except ImportError as exc:
        if warn:
            _warn_not_compiled(model, str(exc))
        return None


def numpy_module(model: str = MODEL) -> ModuleType:
    """The generated NumPy module of shipped ``model``."""
    return importlib.import_module(f"twor_sym._generated.{model}_numpy")


class GeneratedModel:
    """One model's generated code and metadata (read from its NumPy module, as ``derive`` wrote it).

    Attributes: ``name``, ``title``, ``n`` (joints), ``param_names``, ``defaults``, ``param_docs``,
    ``param_bounds`` ("positive", "nonnegative" or "finite"), ``joint_types``, ``joint_limits``, ``planar``,
    ``functions`` and ``function_inputs`` (the inputs of each generated function, ``params`` last),
    ``numpy`` (the module), ``fast`` (the compiled extension, or a stand-in that declines everything).
    """

    def __init__(
        self, numpy: ModuleType, casadi_loader: Any, fast: ModuleType | None, directory: Path | None = None
    ) -> None:
        self.numpy = numpy
        self.directory = directory  # where a user's model was loaded from; None for a shipped one
        self._casadi_loader = casadi_loader
        self.compiled = fast is not None
        self.fast: Any = fast if fast is not None else NotCompiled()
        self.name: str = numpy.MODEL
        self.title: str = numpy.TITLE
        self.n: int = int(numpy.N_JOINTS)
        self.param_names: tuple[str, ...] = tuple(numpy.PARAM_NAMES)
        self.defaults: dict[str, float] = dict(numpy.DEFAULT_PARAMS)
        self.param_docs: dict[str, str] = dict(numpy.PARAM_DOCS)
        self.param_bounds: dict[str, str] = dict(numpy.PARAM_BOUNDS)
        self.joint_types: tuple[str, ...] = tuple(numpy.JOINT_TYPES)
        self.joint_limits: tuple[tuple[float, float], ...] = tuple(numpy.JOINT_LIMITS)
        self.planar: bool = bool(numpy.PLANAR)
        self.convention: str = numpy.CONVENTION
        self.functions: tuple[str, ...] = tuple(numpy.FUNCTIONS)
        self.function_inputs: dict[str, tuple[str, ...]] = dict(numpy.FUNCTION_INPUTS)
        self.output_shapes: dict[str, tuple[int, ...]] = dict(numpy.OUTPUT_SHAPES)

    @functools.cached_property
    def casadi(self) -> ModuleType:
        """The generated CasADi module (imported on first use)."""
        module: ModuleType = self._casadi_loader()
        return module

    def casadi_function(self, name: str) -> Any:
        """The generated ``casadi.Function`` called ``name`` (named inputs, ``params`` last)."""
        if name not in self.casadi.BUILDERS:
            raise ValueError(f"unknown function {name!r}; allowed: {', '.join(self.casadi.BUILDERS)}")
        return _casadi_build(self.casadi, name)

    @classmethod
    @functools.cache
    def shipped(cls, name: str, warn: bool = True) -> GeneratedModel:
        """A model shipped in ``twor_sym._generated``."""
        return cls(
            numpy_module(name),
            lambda: importlib.import_module(f"twor_sym._generated.{name}_casadi"),
            fast_module(name, warn=warn),
        )

    @classmethod
    def from_directory(cls, directory: str | Path) -> GeneratedModel:
        """The model that ``twor-sym derive`` generated into ``directory`` (loaded once per directory)."""
        return _from_directory(Path(directory).resolve())

    @classmethod
    def _load_directory(cls, root: Path) -> GeneratedModel:
        if not root.is_dir():
            raise FileNotFoundError(f"{root} is not a directory; give the --out directory of `twor-sym derive`")
        found = sorted(root.glob("*_numpy.py"))
        if len(found) != 1:
            raise FileNotFoundError(
                f"{root} holds {len(found)} generated NumPy modules (*_numpy.py); a directory written by "
                "`twor-sym derive ARM.toml --out DIR` holds exactly one"
            )
        name = found[0].name[: -len("_numpy.py")]
        numpy = _load_source(f"twor_sym_user_{name}_numpy", found[0])
        suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
        binary = root / f"_fast_{name}{suffix}"
        fast: ModuleType | None = None
        if binary.exists():
            loader = importlib.machinery.ExtensionFileLoader(f"_fast_{name}", str(binary))
            spec = importlib.util.spec_from_file_location(f"_fast_{name}", binary, loader=loader)
            if spec is not None:
                fast = importlib.util.module_from_spec(spec)
                loader.exec_module(fast)
        else:
            _warn_not_compiled(name, f"{binary.name} was not built in {root}")
        casadi = root / f"{name}_casadi.py"
        return cls(numpy, lambda: _load_source(f"twor_sym_user_{name}_casadi", casadi), fast, root)


@functools.cache
def _from_directory(root: Path) -> GeneratedModel:
    return GeneratedModel._load_directory(root)


def _load_source(module_name: str, path: Path) -> ModuleType:
    """Import the generated Python file ``path`` (written by the derivation) under ``module_name``."""
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot import {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    spec.loader.exec_module(module)
    return module


@functools.cache
def _casadi_build(module: ModuleType, name: str) -> Any:
    return module.build(name)


def casadi_function(name: str, model: str = MODEL) -> Any:
    """The generated ``casadi.Function`` called ``name`` of shipped ``model`` (named inputs), built once.

    >>> f = casadi_function("inverse_dynamics")
    >>> f.name_in(), f.name_out()
    (['q', 'dq', 'ddq', 'params'], ['tau'])
    """
    return GeneratedModel.shipped(model, warn=False).casadi_function(name)


def c_sources(model: str = MODEL) -> tuple[Path, Path]:
    """Paths of the generated C source and header of shipped ``model``."""
    root = resources.files("twor_sym._generated")
    return Path(str(root / f"{model}.c")), Path(str(root / f"{model}.h"))


def latex_files(model: str = MODEL) -> tuple[Path, Path]:
    """Paths of the generated LaTeX equation fragments and the standalone document of shipped ``model``."""
    root = resources.files("twor_sym._generated") / "latex"
    return Path(str(root / f"{model}_equations.tex")), Path(str(root / f"{model}_document.tex"))
