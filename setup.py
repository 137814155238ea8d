"""Build the optional compiled extensions from the C that ``make derive`` generated (``generated/``), one per model.

The kernels (``generated/<model>.c``) are compiled with ``-O3 -ffast-math`` so that GCC vectorises their sine and
cosine loops with glibc's libmvec; the Python glue (``generated/<model>_glue.c``) is compiled without it, so its
finiteness checks stay, and ``-ffast-math`` is never passed to the linker (which would change the floating-point
mode of the whole process). If the fast build fails, a plain build is tried; if that fails too, the package
installs without the extension and runs on its NumPy path, saying so once when first used.
"""

from __future__ import annotations

import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

FAST = ["-O3", "-ffast-math", "-std=c99"]
PLAIN = ["-O2", "-std=c99"]
GLUE = ["-O3"]


class BuildGenerated(build_ext):
    """Compile the kernels and the glue with their own flags, then link; never fail the install."""

    def build_extension(self, ext: Extension) -> None:
        """Compile ``ext``: the fast flags first, then plain ones; give up with a message, not an error."""
        import numpy

        target = Path(self.get_ext_fullpath(ext.name))
        newest = max(Path(s).stat().st_mtime for s in ext.sources)
        if not self.force and target.exists() and target.stat().st_mtime >= newest:
            return  # up to date with its generated C
        kernels = [s for s in ext.sources if not s.endswith("_glue.c")]
        glue = [s for s in ext.sources if s.endswith("_glue.c")]
        include = [numpy.get_include(), "generated"]
        for flags, libraries in ((FAST, ["m", "mvec"]), (PLAIN, ["m"])):
            try:
                objects = self.compiler.compile(
                    kernels, output_dir=self.build_temp, include_dirs=include, extra_postargs=flags
                )
                objects += self.compiler.compile(
                    glue, output_dir=self.build_temp, include_dirs=include, extra_postargs=GLUE
                )
                self.compiler.link_shared_object(
                    objects, self.get_ext_fullpath(ext.name), libraries=libraries, build_temp=self.build_temp
                )
                return
            except Exception as exc:  # noqa: BLE001 - any compiler failure means: try the next way
                print(f"twor-sym: building {ext.name} with {' '.join(flags)} failed: {exc}", file=sys.stderr)
        print(f"twor-sym: {ext.name} not built; the package will use its NumPy path", file=sys.stderr)


MODELS = sorted(p.name[: -len("_glue.c")] for p in Path("generated").glob("*_glue.c"))

setup(
    ext_modules=[
        Extension(f"twor_sym._fast_{m}", sources=[f"generated/{m}.c", f"generated/{m}_glue.c"]) for m in MODELS
    ],
    cmdclass={"build_ext": BuildGenerated},
)
