"""Build the optional compiled extensions from the C that ``make derive`` generated (``generated/``), one per model.

The kernels (``generated/<model>_part<k>.c`` and ``generated/<model>_packed<k>.c``, split so that they compile in
parallel) are compiled with ``-O3 -ffast-math`` so that GCC vectorises their sine and
cosine loops with glibc's libmvec; the Python glue (``generated/<model>_glue.c``) is compiled without it, so its
finiteness checks stay, and ``-ffast-math`` is never passed to the linker (which would change the floating-point
mode of the whole process). If the fast build fails, a plain build is tried; if that fails too, the package
installs without the extension and runs on its NumPy path, saying so once when first used.

Each object file is cached under ``build/`` by a hash of what it is made from (the source, the headers it includes,
the flags, the compiler, NumPy's and Python's versions), so the C is compiled once per change: a derive that
changes only the glue recompiles only the glue. The extensions build in parallel, one per core, and each compile
says what it compiles and how long it took.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import sysconfig
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

FAST = ["-O3", "-ffast-math", "-std=c99"]
PLAIN = ["-O2", "-std=c99"]
GLUE = ["-O3"]


class BuildGenerated(build_ext):
    """Compile the kernels and the glue with their own flags, then link; never fail the install."""

    def finalize_options(self) -> None:
        """Build the extensions in parallel, one per core, unless told otherwise."""
        super().finalize_options()
        if self.parallel is None:
            self.parallel = os.cpu_count() or 1

    def _compile(self, source: str, include: list[str], flags: list[str]) -> str:
        """The object file of ``source``: from the cache when nothing it is made from has changed."""
        import numpy

        header = Path(source).with_name(_MODEL_OF[source] + ".h")
        key = hashlib.sha256()
        for part in (
            Path(source).read_bytes(),
            header.read_bytes() if header.exists() else b"",
            " ".join(flags + include + list(self.compiler.compiler_so)).encode(),
            f"{numpy.__version__} {sys.version} {sysconfig.get_platform()}".encode(),
        ):
            key.update(hashlib.sha256(part).digest())
        cached = Path(self.build_temp) / "objects" / f"{Path(source).stem}-{key.hexdigest()[:20]}.o"
        if cached.exists():
            return str(cached)
        start = time.perf_counter()
        print(f"twor-sym: compiling {source} ({' '.join(flags)})", file=sys.stderr, flush=True)
        scratch = Path(self.build_temp) / f"scratch-{os.getpid()}-{cached.stem}"
        (objects,) = self.compiler.compile(
            [source], output_dir=str(scratch), include_dirs=include, extra_postargs=flags
        )
        cached.parent.mkdir(parents=True, exist_ok=True)
        os.replace(objects, cached)  # whole or not at all: a compile that was interrupted leaves no object
        shutil.rmtree(scratch, ignore_errors=True)
        print(f"twor-sym: compiled {source} in {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)
        return str(cached)

    def build_extension(self, ext: Extension) -> None:
        """Compile ``ext``: the fast flags first, then plain ones; give up with a message, not an error."""
        import numpy

        target = Path(self.get_ext_fullpath(ext.name))
        kernels = [s for s in ext.sources if not s.endswith("_glue.c")]
        glue = [s for s in ext.sources if s.endswith("_glue.c")]
        include = [numpy.get_include(), "generated"]
        for flags, libraries in ((FAST, ["m", "mvec"]), (PLAIN, ["m"])):
            try:
                jobs = [(s, flags) for s in kernels] + [(s, GLUE) for s in glue]
                with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
                    objects = list(pool.map(lambda job: self._compile(job[0], include, job[1]), jobs))
                # Linked again unless the extension there was linked from these very objects (their names hold
                # the hashes of what they are made from): a modification time could not tell a source restored
                # within the same second from the one it replaced.
                key = " ".join([*objects, *libraries, target.name])
                record = Path(self.build_temp) / "links" / f"{ext.name}.key"
                if self.force or not target.exists() or not record.exists() or record.read_text() != key:
                    record.unlink(missing_ok=True)
                    self.compiler.force = True  # the linker's own check is by modification time too
                    self.compiler.link_shared_object(
                        objects, str(target), libraries=libraries, build_temp=self.build_temp, target_lang="c"
                    )
                    record.parent.mkdir(parents=True, exist_ok=True)
                    record.write_text(key)
                return
            except Exception as exc:  # noqa: BLE001 - any compiler failure means: try the next way
                print(f"twor-sym: building {ext.name} with {' '.join(flags)} failed: {exc}", file=sys.stderr)
        print(f"twor-sym: {ext.name} not built; the package will use its NumPy path", file=sys.stderr)


MODELS = sorted(p.name[: -len("_glue.c")] for p in Path("generated").glob("*_glue.c"))
# TWOR_SYM_MODELS=twor,puma560 builds only those (make paper needs the 2-R's alone); TWOR_SYM_MODELS= (empty)
# builds none, for an editable install whose extensions `make` then builds in place, once, from the object cache.
_chosen = os.environ.get("TWOR_SYM_MODELS")
if _chosen is not None:
    _unknown = sorted(set(filter(None, _chosen.split(","))) - set(MODELS))
    if _unknown:
        sys.exit(f"TWOR_SYM_MODELS: no generated model {_unknown[0]!r}; the models are {', '.join(MODELS)}")
    MODELS = [m for m in MODELS if m in _chosen.split(",")]


def _sources(model: str) -> list[str]:
    """The generated C of ``model``: its parts, its batch kernels, then its glue."""
    out = []
    for kind in ("part", "packed"):
        found = [
            p for p in Path("generated").glob(f"{model}_{kind}*.c") if p.stem[len(model) + len(kind) + 1 :].isdigit()
        ]
        out += [str(p) for p in sorted(found, key=lambda p: int(p.stem[len(model) + len(kind) + 1 :]))]
    return [*out, f"generated/{model}_glue.c"]


_MODEL_OF = {source: m for m in MODELS for source in _sources(m)}

setup(
    ext_modules=[Extension(f"twor_sym._fast_{m}", sources=_sources(m)) for m in MODELS],
    cmdclass={"build_ext": BuildGenerated},
)
