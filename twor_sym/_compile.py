"""Compile the generated C of a user's arm into its extension module, in the directory it was generated in.

The kernels with ``-ffast-math`` (vectorised sines and cosines through glibc's libmvec) at the optimisation
chosen (``OPTIMISE``: "quick" by default, "full" as the shipped models' build, ``setup.py``), the glue without
``-ffast-math`` (so its finiteness checks stay), and no ``-ffast-math`` at link time; if that fails, a plain build;
if that fails too, no extension (the arm then runs on its NumPy path). The files compile in parallel, and each
object is cached by a hash of what it is made from. Written here rather than through setuptools, which a runtime
environment may lack.
"""

from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from twor_sym.errors import InternalError

# The generated C comes in parts (derive.codegen.split_for_compiling): ``<name>_part<k>.c``, the one-sample functions
# and their loops, and ``<name>_packed<k>.c``, the vectorised batch kernels, compiled in parallel.
#
# Flags, measured on the xArm7's kernels (2-core AMD EPYC, gcc 12; 270 CPU-s as one file with the full flags):
# - "full" (the shipped models' build, setup.py): everything -O3 -ffast-math, the batch kernels cloned for
#   x86-64-v4, AVX2 and the baseline (target_clones). The clones are most of the time: 78 of the 270 CPU-s went
#   to one kernel, 18 s of it without them.
# - "quick" (twor-sym derive's default): the one-sample functions at -O1 (a single call is as fast as at -O3: its
#   time is the call, not the arithmetic), the batch kernels at -O3 without clones (SSE2 vectors): about 75
#   CPU-s, 43 s on 2 cores, with batches 1.4-1.7x slower than "full" (inverse dynamics 154 against 113 ns a
#   sample, the Coriolis matrix 1721 against 985).
OPTIMISE = ("quick", "full")
_KERNEL = ["-ffast-math", "-std=c99"]
PLAIN = ["-O2", "-std=c99"]
GLUE = ["-O3"]
# One compile may take this long before it is stopped (a budget, not an expectation).
COMPILE_TIMEOUT = 900.0


def kernel_flags(source: Path, name: str, optimise: str) -> list[str]:
    """The flags of one generated C file of model ``name`` at ``optimise`` ("quick" or "full")."""
    if source.name.endswith("_glue.c"):
        return list(GLUE)
    if optimise == "full":
        return ["-O3", *_KERNEL]
    if source.name.startswith(f"{name}_packed"):
        return ["-O3", *_KERNEL, f"-D{name.upper()}_NO_CLONES"]
    return ["-O1", *_KERNEL]


def kernel_sources(directory: Path, name: str) -> list[Path]:
    """The generated C kernel files of model ``name`` in ``directory`` (every part, in name order)."""
    parts = [p for p in directory.glob(f"{name}_part*.c") if p.stem[len(name) + 5 :].isdigit()]
    packed = [p for p in directory.glob(f"{name}_packed*.c") if p.stem[len(name) + 7 :].isdigit()]
    return sorted(parts, key=lambda p: int(p.stem[len(name) + 5 :])) + sorted(
        packed, key=lambda p: int(p.stem[len(name) + 7 :])
    )


def extension_path(directory: Path, name: str) -> Path:
    """Where the extension of model ``name`` lives in ``directory``."""
    return directory / f"_fast_{name}{sysconfig.get_config_var('EXT_SUFFIX') or '.so'}"


def compiler() -> list[str] | None:
    """The C compiler command (``$CC``, Python's own, or ``cc``), or ``None`` when there is none."""
    cmd = shlex.split(os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc")
    return cmd if cmd and shutil.which(cmd[0]) else None


def cache_directory() -> Path | None:
    """Where compiled objects are kept between runs (``objects/`` in the directory), or ``None``.

    ``$TWOR_SYM_CACHE``, else ``$XDG_CACHE_HOME/twor-sym`` (or ``~/.cache/twor-sym``); ``None`` when
    ``TWOR_SYM_CACHE`` is set empty or the directory cannot be made.
    """
    chosen = os.environ.get("TWOR_SYM_CACHE")
    if chosen == "":
        return None
    root = Path(chosen) if chosen else Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "twor-sym"
    try:
        (root / "objects").mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return root / "objects"


def _compiler_identity(cc: list[str]) -> str:
    try:
        done = subprocess.run([*cc, "--version"], capture_output=True, text=True, timeout=30)
        return shlex.join(cc) + " " + done.stdout.splitlines()[0] if done.stdout else shlex.join(cc)
    except (OSError, subprocess.SubprocessError):
        return shlex.join(cc)


def _object(
    cc: list[str], identity: str, source: Path, header: Path, flags: list[str], include: list[str], scratch: Path
) -> tuple[Path, bool]:
    """The object file of ``source``: from the cache when nothing it is made from changed; (path, from cache)."""
    import numpy

    key = hashlib.sha256()
    for part in (
        source.read_bytes(),
        header.read_bytes() if header.exists() else b"",
        " ".join(flags).encode(),
        f"{identity} {numpy.__version__} {sys.version} {sysconfig.get_platform()}".encode(),
    ):
        key.update(hashlib.sha256(part).digest())
    cache = cache_directory()
    cached = cache / f"{source.stem}-{key.hexdigest()[:24]}.o" if cache is not None else None
    if cached is not None and cached.exists():
        return cached, True
    out = scratch / f"{source.stem}.o"
    subprocess.run(
        [*cc, "-fPIC", *flags, *include, "-c", str(source), "-o", str(out)],
        check=True,
        capture_output=True,
        text=True,
        timeout=COMPILE_TIMEOUT,
    )
    if cached is None:
        return out, False
    partial = cached.with_name(f".{cached.name}.{os.getpid()}.{threading.get_ident()}")
    try:
        shutil.copyfile(out, partial)
        os.replace(partial, cached)  # whole or not at all
    except OSError:
        partial.unlink(missing_ok=True)
        return out, False
    return cached, False


def build_extension(
    directory: Path, name: str, optimise: str = "quick", progress: Any = None
) -> tuple[Path | None, str]:
    """Compile the generated C of ``name`` in ``directory`` into its extension; returns (path or None, log).

    The files compile in parallel, one per core, the largest first; each object is cached (``cache_directory``).
    ``progress`` (a ``Progress``) hears of each file as it is done.
    """
    import numpy

    if optimise not in OPTIMISE:
        raise ValueError(f"optimise {optimise!r}; allowed: {', '.join(OPTIMISE)}")
    cc = compiler()
    if cc is None:
        return None, "no C compiler found (set CC, or install gcc); the arm will use its NumPy path"
    include = [f"-I{sysconfig.get_paths()['include']}", f"-I{numpy.get_include()}", f"-I{directory}"]
    out = extension_path(directory, name)
    sources = sorted([*kernel_sources(directory, name), directory / f"{name}_glue.c"], key=lambda p: -p.stat().st_size)
    identity = _compiler_identity(cc)
    header = directory / f"{name}.h"
    log: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        for fallback, libraries in ((False, ["-lm", "-lmvec"]), (True, ["-lm"])):
            jobs = [
                (s, PLAIN if fallback and not s.name.endswith("_glue.c") else kernel_flags(s, name, optimise))
                for s in sources
            ]
            scratch = Path(tmp) / ("plain" if fallback else "fast")
            scratch.mkdir()
            try:
                objects: dict[Path, Path] = {}
                with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
                    started = time.perf_counter()
                    futures = {
                        pool.submit(_object, cc, identity, s, header, f, include, scratch): (s, f) for s, f in jobs
                    }
                    for done, future in enumerate(as_completed(futures), start=1):
                        source, flags = futures[future]
                        path, cached = future.result()
                        objects[source] = path
                        if progress is not None:
                            elapsed = time.perf_counter() - started
                            how = "from the cache" if cached else f"{' '.join(flags)}; done {elapsed:.1f} s in"
                            size = source.stat().st_size // 1024
                            progress.step(f"compiled {source.name} ({size} kB; {how}) [{done}/{len(jobs)}]")
                link = [*cc, "-shared", *(str(objects[s]) for s in sorted(objects)), *libraries, "-o", str(out)]
                subprocess.run(link, check=True, capture_output=True, text=True, timeout=COMPILE_TIMEOUT)
                return out, "\n".join(log)
            except subprocess.CalledProcessError as exc:
                log.append(f"{shlex.join(exc.cmd)} failed:\n{exc.stderr}")
            except subprocess.TimeoutExpired as exc:
                log.append(f"{shlex.join(exc.cmd)} did not finish within {COMPILE_TIMEOUT:.0f} s")
    return None, "\n".join(log)


def compile_into_tree(directory: Path, name: str, progress: Any, optimise: str = "quick") -> str:
    """Compile the extension of ``name`` in ``directory`` for ``twor-sym derive``; returns what happened, in words.

    No compiler is no error (the arm runs on its NumPy path, and the words say how to get one); a compiler that
    fails on the generated C is: an ``InternalError`` naming the first error, with the whole log in a file.
    """
    if compiler() is None:
        return "not compiled: no C compiler found (set CC, or install gcc); the arm runs on its NumPy path"
    sources = kernel_sources(directory, name)
    size = sum(p.stat().st_size for p in sources) // 1024
    cores = os.cpu_count() or 1
    progress.step(
        f"compiling the generated C of {name} ({len(sources)} files, {size} kB; {optimise}; {cores} at a time)"
    )
    start = time.perf_counter()
    path, log = build_extension(directory, name, optimise, progress)
    if path is None:
        errors = [line.strip() for line in log.splitlines() if "error" in line]
        with tempfile.NamedTemporaryFile("w", prefix=f"twor-sym-compile-{name}-", suffix=".log", delete=False) as f:
            f.write(log)
        raise InternalError(
            f"compiling the generated C of {name} failed: {errors[0] if errors else 'see the log'} "
            f"(whole log: {f.name}); nothing was written"
        )
    return f"compiled {path.name} in {time.perf_counter() - start:.1f} s ({optimise})"
