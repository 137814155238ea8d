"""File output: every file, and every output directory, is written whole or not at all."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all (a temporary file in the same folder, then a rename).

    A symbolic link is written through (its target is replaced); a path that is neither a regular file nor
    absent (a FIFO, a terminal, /dev/stdout) is written to directly, since it cannot be replaced.
    """
    path = Path(path)
    if path.is_symlink():
        path = path.resolve()
    if path.exists() and not path.is_file():
        if path.is_dir():
            raise IsADirectoryError(f"{path} is a directory; give a file name")
        with open(path, "wb") as stream:
            stream.write(data)
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_directory(files: Mapping[str, bytes], dest: Path, finish: Callable[[Path], None] | None = None) -> None:
    """Replace the directory ``dest`` by exactly ``files`` (relative path -> bytes), whole or not at all.

    The files are written in a temporary sibling directory (where ``finish``, if given, may add or change
    files), which then takes the place of ``dest``: the old tree is renamed aside first and restored if the
    second rename fails, so an interruption leaves the old tree or the new one, never a mix of two runs and no
    stale file of an earlier run. A ``dest`` that exists and is not a directory is refused before anything is
    written.
    """
    dest = Path(dest)
    if dest.exists() and not dest.is_dir():
        raise NotADirectoryError(f"{dest} exists and is not a directory; give a directory to write into")
    dest = dest.resolve()
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}-new-", dir=dest.parent))
    old: Path | None = None
    try:
        for rel, data in sorted(files.items()):
            path = tmp / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        if finish is not None:
            finish(tmp)
        tmp.chmod(0o755)
        if dest.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{dest.name}-old-", dir=dest.parent))
            os.rename(dest, old / dest.name)
        try:
            os.rename(tmp, dest)
        except BaseException:
            if old is not None and not dest.exists():
                os.rename(old / dest.name, dest)
            raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
        if old is not None:
            shutil.rmtree(old)
