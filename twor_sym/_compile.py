"""Compile the generated C of a user's arm into its extension module, in the directory it was generated in.

The same flags as the shipped models' build (``setup.py``): the kernels with ``-O3 -ffast-math`` (vectorised
sines and cosines through glibc's libmvec), the glue without ``-ffast-math`` (so its finiteness checks stay),
and no ``-ffast-math`` at link time; if that fails, a plain build; if that fails too, no extension (the arm then
runs on its NumPy path). Written here rather than through setuptools, which a runtime environment may lack.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sysconfig
import tempfile
import time
from pathlib import Path
from typing import Any

from twor_sym.errors import InternalError

FAST = ["-O3", "-ffast-math", "-std=c99"]
PLAIN = ["-O2", "-std=c99"]
GLUE = ["-O3"]


def extension_path(directory: Path, name: str) -> Path:
    """Where the extension of model ``name`` lives in ``directory``."""
    return directory / f"_fast_{name}{sysconfig.get_config_var('EXT_SUFFIX') or '.so'}"


def compiler() -> list[str] | None:
    """The C compiler command (``$CC``, Python's own, or ``cc``), or ``None`` when there is none."""
    cmd = shlex.split(os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc")
    return cmd if cmd and shutil.which(cmd[0]) else None


def build_extension(directory: Path, name: str) -> tuple[Path | None, str]:
    """Compile ``directory/<name>.c`` and ``<name>_glue.c`` into the extension; returns (path or None, log)."""
    import numpy

    cc = compiler()
    if cc is None:
        return None, "no C compiler found (set CC, or install gcc); the arm will use its NumPy path"
    include = [f"-I{sysconfig.get_paths()['include']}", f"-I{numpy.get_include()}", f"-I{directory}"]
    out = extension_path(directory, name)
    log: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        for flags, libraries in ((FAST, ["-lm", "-lmvec"]), (PLAIN, ["-lm"])):
            kernels, glue = Path(tmp) / "kernels.o", Path(tmp) / "glue.o"
            steps = [
                [*cc, "-fPIC", *flags, *include, "-c", str(directory / f"{name}.c"), "-o", str(kernels)],
                [*cc, "-fPIC", *GLUE, *include, "-c", str(directory / f"{name}_glue.c"), "-o", str(glue)],
                [*cc, "-shared", str(kernels), str(glue), *libraries, "-o", str(out)],
            ]
            try:
                for step in steps:
                    subprocess.run(step, check=True, capture_output=True, text=True)
                return out, "\n".join(log)
            except subprocess.CalledProcessError as exc:
                log.append(f"{shlex.join(exc.cmd)} failed:\n{exc.stderr}")
    return None, "\n".join(log)


def compile_into_tree(directory: Path, name: str, progress: Any) -> str:
    """Compile the extension of ``name`` in ``directory`` for ``twor-sym derive``; returns what happened, in words.

    No compiler is no error (the arm runs on its NumPy path, and the words say how to get one); a compiler that
    fails on the generated C is: an ``InternalError`` naming the first error, with the whole log in a file.
    """
    if compiler() is None:
        return "not compiled: no C compiler found (set CC, or install gcc); the arm runs on its NumPy path"
    progress.step(f"compiling the generated C of {name} ({(directory / f'{name}.c').stat().st_size // 1024} kB)")
    start = time.perf_counter()
    path, log = build_extension(directory, name)
    if path is None:
        errors = [line.strip() for line in log.splitlines() if "error" in line]
        with tempfile.NamedTemporaryFile("w", prefix=f"twor-sym-compile-{name}-", suffix=".log", delete=False) as f:
            f.write(log)
        raise InternalError(
            f"compiling the generated C of {name} failed: {errors[0] if errors else 'see the log'} "
            f"(whole log: {f.name}); nothing was written"
        )
    return f"compiled {path.name} in {time.perf_counter() - start:.1f} s"
