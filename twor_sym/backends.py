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
import json
import sys
import sysconfig
import warnings
from importlib import resources
from pathlib import Path
from types import ModuleType
from typing import Any

from twor_sym import _manifest
from twor_sym.errors import GeneratedCodeError, InvalidArgumentError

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


def _warn_not_compiled(model: str, reason: str, force: bool = False) -> None:
    if model in _FAST_WARNED and not force:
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
    ``param_bounds`` ("positive", "nonnegative" or "finite"), ``joint_types``, ``joint_limits``, ``velocity_limits``,
    ``effort_limits``, ``planar``,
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
        self.velocity_limits: tuple[float, ...] = tuple(numpy.VELOCITY_LIMITS)
        self.effort_limits: tuple[float, ...] = tuple(numpy.EFFORT_LIMITS)
        self.planar: bool = bool(numpy.PLANAR)
        self.convention: str = numpy.CONVENTION
        self.functions: tuple[str, ...] = tuple(numpy.FUNCTIONS)
        self.function_inputs: dict[str, tuple[str, ...]] = dict(numpy.FUNCTION_INPUTS)
        self.output_shapes: dict[str, tuple[int, ...]] = dict(numpy.OUTPUT_SHAPES)
        # What makes two loads the same model: a shipped one's name, or a directory and its manifest.
        self.identity: tuple[str, ...] = ("shipped", self.name)

    @functools.cached_property
    def casadi(self) -> ModuleType:
        """The generated CasADi module (imported on first use)."""
        module: ModuleType = self._casadi_loader()
        return module

    def casadi_function(self, name: str) -> Any:
        """The generated ``casadi.Function`` called ``name`` (named inputs, ``params`` last)."""
        if name not in self.casadi.BUILDERS:
            raise InvalidArgumentError(f"unknown function {name!r}; allowed: {', '.join(self.casadi.BUILDERS)}")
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
        """The model that ``twor-sym derive`` generated into ``directory``, checked against its manifest.

        Loaded once per directory and manifest: a directory derived again (a changed arm) is loaded anew. Every
        module must be the bytes its manifest records (else a ``GeneratedCodeError`` naming the file); a compiled
        extension that is not the one the manifest records (copied in from another derivation, truncated) is
        never loaded: the arm then runs on its NumPy path, with a warning.
        """
        root = Path(directory).resolve()
        if not root.is_dir():
            raise GeneratedCodeError(f"{root} is not a directory; give the --out directory of `twor-sym derive`")
        try:
            manifest_bytes = (root / _manifest.MANIFEST).read_bytes()
        except OSError:
            raise GeneratedCodeError(
                f"{root} has no {_manifest.MANIFEST}: it was not written by `twor-sym derive` (or by a twor-sym "
                "older than the manifest); derive it again"
            ) from None
        try:
            listed = sorted(json.loads(manifest_bytes.decode("ascii")).get("files", {}))
        except (UnicodeDecodeError, ValueError, AttributeError):
            listed = []  # malformed: _load_directory names the problem
        # Loaded once per state of the directory: its manifest and the identity of every file it lists (a file
        # replaced by a re-derive, even with the same bytes, or a damaged one, is loaded and checked anew).
        state = tuple(_identity(root / rel) for rel in listed)
        return _from_directory(root, _manifest.digest(manifest_bytes), state)

    @classmethod
    def _load_directory(cls, root: Path) -> GeneratedModel:
        try:
            manifest = _manifest.read(root)
        except _manifest.ManifestError as exc:
            raise GeneratedCodeError(str(exc)) from None
        assert manifest is not None  # from_directory read it
        listed: dict[str, str] = manifest["files"]
        found = sorted(rel for rel in listed if rel.endswith("_numpy.py") and "/" not in rel)
        if len(found) != 1:
            raise GeneratedCodeError(
                f"{root}: its manifest lists {len(found)} generated NumPy modules (*_numpy.py); a directory written "
                "by `twor-sym derive ARM.toml --out DIR` holds exactly one"
            )
        name = found[0][: -len("_numpy.py")]
        numpy = _load_verified(f"twor_sym_user_{name}_numpy", root, f"{name}_numpy.py", listed)
        casadi_rel = f"{name}_casadi.py"
        _verified_bytes(root, casadi_rel, listed)  # checked now, so that a missing module is said at load
        suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
        binary_rel = f"_fast_{name}{suffix}"
        binary = root / binary_rel
        fast: ModuleType | None = None
        if binary_rel not in listed:
            reason = f"{binary_rel} was not built in {root}" + (
                " (the file there is not the one derived with these modules, so it is not used)"
                if binary.exists()
                else ""
            )
            _warn_not_compiled(name, reason, force=binary.exists())
        elif not binary.is_file() or _manifest.file_digest(binary) != listed[binary_rel]:
            _warn_not_compiled(
                name,
                f"{binary} is not the extension built from this derivation (missing, changed or copied in from "
                "another one), so it is not loaded; derive again to rebuild it",
                force=True,
            )
        else:
            fast = _load_extension(name, binary, listed[binary_rel])
        model = cls(numpy, lambda: _load_verified(f"twor_sym_user_{name}_casadi", root, casadi_rel, listed), fast, root)
        model.identity = ("directory", str(root), _manifest.file_digest(root / _manifest.MANIFEST))
        return model


@functools.cache
def _from_directory(root: Path, manifest_digest: str, state: tuple[tuple[int, ...], ...]) -> GeneratedModel:
    return GeneratedModel._load_directory(root)


def _identity(path: Path) -> tuple[int, ...]:
    """A file's identity: device, inode, size and modification time; ``()`` when it is missing."""
    try:
        st = path.stat()
    except OSError:
        return ()
    return (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


def _verified_bytes(root: Path, rel: str, listed: dict[str, str]) -> bytes:
    """The bytes of ``root/rel`` if they are the ones the manifest records; else a ``GeneratedCodeError``."""
    path = root / rel
    if rel not in listed:
        raise GeneratedCodeError(f"{path}: not listed in {_manifest.MANIFEST}; derive the arm again")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise GeneratedCodeError(f"{path}: cannot be read ({exc.strerror}); derive the arm again") from None
    if _manifest.digest(data) != listed[rel]:
        raise GeneratedCodeError(
            f"{path}: changed since it was derived (truncated, edited, or copied in from another derivation: its "
            "SHA-256 is not the manifest's); derive the arm again"
        )
    return data


def _load_verified(module_name: str, root: Path, rel: str, listed: dict[str, str]) -> ModuleType:
    """Run the generated Python file ``root/rel`` from the very bytes checked against the manifest.

    The source is compiled from those bytes, not through the import system, so no stale ``__pycache__`` of an
    earlier derivation can stand in for it.
    """
    data = _verified_bytes(root, rel, listed)
    module = ModuleType(module_name)
    module.__file__ = str(root / rel)
    code = compile(data, str(root / rel), "exec", dont_inherit=True)
    sys.modules[module_name] = module
    exec(code, module.__dict__)  # the derivation's own output, checked above against its manifest
    return module


# The extension files loaded in this process, by path: their digest. A re-derived extension at the same path is
# loaded from a copy under another name, since the dynamic loader would hand back the library already mapped.
_LOADED_EXTENSIONS: dict[Path, str] = {}


def _load_extension(name: str, binary: Path, expected: str) -> ModuleType:
    import shutil
    import tempfile

    path = binary
    if _LOADED_EXTENSIONS.get(binary, expected) != expected:
        copy_dir = Path(tempfile.mkdtemp(prefix="twor-sym-ext-"))
        path = copy_dir / f"{binary.stem.split('.')[0]}-{expected[:16]}{binary.suffix}"
        shutil.copyfile(binary, path)
        if _manifest.file_digest(path) != expected:
            raise GeneratedCodeError(f"{binary}: changed while it was being loaded; load it again")
    else:
        _LOADED_EXTENSIONS[binary] = expected
    loader = importlib.machinery.ExtensionFileLoader(f"_fast_{name}", str(path))
    spec = importlib.util.spec_from_file_location(f"_fast_{name}", path, loader=loader)
    if spec is None:  # pragma: no cover - an extension path always has a spec
        raise GeneratedCodeError(f"{binary}: cannot be imported")
    fast = importlib.util.module_from_spec(spec)
    loader.exec_module(fast)
    return fast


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


def c_sources(model: str = MODEL) -> tuple[tuple[Path, ...], Path]:
    """Paths of the generated C sources (its parts, split to compile in parallel) and header of shipped ``model``."""
    from twor_sym._compile import kernel_sources

    root = Path(str(resources.files("twor_sym._generated")))
    return tuple(kernel_sources(root, model)), root / f"{model}.h"


def latex_files(model: str = MODEL) -> tuple[Path, Path]:
    """Paths of the generated LaTeX equation fragments and the standalone document of shipped ``model``."""
    root = resources.files("twor_sym._generated") / "latex"
    return Path(str(root / f"{model}_equations.tex")), Path(str(root / f"{model}_document.tex"))
