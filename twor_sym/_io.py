"""File output: every file, and every output directory, is written whole or not at all, and only where twor-sym may.

An output directory is replaced only when it is absent, empty, or was written by twor-sym (its manifest,
``twor_sym._manifest``, lists every file in it): a command never deletes what it did not write.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from twor_sym import _manifest
from twor_sym.errors import InvalidArgumentError, TworSymError


class OutputDirectoryError(TworSymError):
    """An output directory that twor-sym may not replace: it holds files twor-sym did not write."""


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


def claim_file(path: Path, marker: bytes) -> None:
    """Refuse, before any work, to replace a file that twor-sym did not write.

    ``path`` may be absent, or a regular file whose first 4 kB hold ``marker`` (the signature of the writer that
    made it); anything else is an ``OutputDirectoryError`` naming it.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputDirectoryError(f"{path} is a directory; give a file name")
    if not path.exists():
        return
    with open(path, "rb") as stream:
        head = stream.read(4096)
    if marker not in head:
        raise OutputDirectoryError(
            f"{path} exists and twor-sym did not write it; give a new file name (or remove it): nothing was written"
        )


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _sweep_stale(dest: Path) -> None:
    """Remove the temporary siblings (``.NAME-new-PID-*``, ``.NAME-old-PID-*``) of runs whose process is gone.

    Every run names its temporaries after its process; one killed outright (SIGKILL, a power cut) could not remove
    them, so the next run into the same place does.
    """
    pattern = re.compile(rf"^\.{re.escape(dest.name)}-(new|old)-(\d+)-[A-Za-z0-9_]+$")
    for sibling in dest.parent.iterdir():
        m = pattern.match(sibling.name)
        if m and int(m.group(2)) != os.getpid() and not _pid_alive(int(m.group(2))) and sibling.is_dir():
            shutil.rmtree(sibling, ignore_errors=True)


def ownership(dest: Path, ours: frozenset[str] = frozenset()) -> str:
    """Why twor-sym may replace ``dest``, as a token that changes when its contents do; refuses otherwise.

    ``dest`` may be replaced when it is absent, an empty directory, or a directory whose manifest (written by
    twor-sym) lists every file in it; ``ours`` names further files a run builds there itself (a compiled
    extension). Anything else is an ``OutputDirectoryError`` naming the files that would be lost.
    """
    if dest.is_symlink():
        if not dest.exists():
            raise OutputDirectoryError(f"{dest} is a broken symbolic link; remove it or give another directory")
        dest = dest.resolve()  # a link to a directory is written through, as a link to a file is
    if not dest.exists():
        return "absent"
    if not dest.is_dir():
        raise OutputDirectoryError(f"{dest} exists and is not a directory; give a directory to write into")
    entries = [e for e in os.listdir(dest) if e not in _manifest.IGNORED_DIRS]
    if not entries:
        return "empty"
    try:
        manifest = _manifest.read(dest)
    except _manifest.ManifestError as exc:
        raise OutputDirectoryError(
            f"{dest} holds a file twor-sym cannot read as its manifest ({exc}); refused"
        ) from None
    if manifest is None:
        shown = ", ".join(sorted(entries)[:3]) + (f" and {len(entries) - 3} more" if len(entries) > 3 else "")
        raise OutputDirectoryError(
            f"{dest} is not empty and twor-sym did not write it (it holds {shown} and no {_manifest.MANIFEST}); "
            "give a new or empty directory: nothing was written"
        )
    foreign = [rel for rel in _manifest.listing(dest) if rel not in manifest["files"] and rel not in ours]
    if foreign:
        shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
        raise OutputDirectoryError(
            f"{dest} holds files that twor-sym did not write there ({shown}); move them out or give another "
            "directory: nothing was written"
        )
    return _manifest.file_digest(dest / _manifest.MANIFEST)


class _ParentLock:
    """An exclusive lock on a directory (``flock`` on its descriptor), held while a run swaps its output in.

    It serialises the final check-and-rename of concurrent runs into the same parent, and leaves no file behind.
    Where ``flock`` is missing (not POSIX) it does nothing.
    """

    def __init__(self, directory: Path) -> None:
        self.directory = directory
        self.fd: int | None = None

    def __enter__(self) -> _ParentLock:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return self
        self.fd = os.open(self.directory, os.O_RDONLY)
        fcntl.flock(self.fd, fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing releases the lock


def write_directory(
    files: Mapping[str, bytes],
    dest: Path,
    finish: Callable[[Path], None] | None = None,
    meta: Mapping[str, Any] | None = None,
    ours: frozenset[str] = frozenset(),
) -> None:
    """Replace the directory ``dest`` by exactly ``files`` (relative path -> bytes), whole or not at all.

    ``dest`` must be absent, empty, or written by twor-sym before (``ownership``): anything else is refused before
    anything is written. The files are written in a temporary sibling directory (where ``finish``, if given, may
    add or change files), then the manifest of all of them (``twor_sym._manifest``, with ``meta``), and the new
    tree takes the place of ``dest``: the old tree is renamed aside first and restored if the second rename fails,
    so an interruption leaves the old tree or the new one, never a mix of two runs. The swap happens under a lock
    on the parent, after checking that ``dest`` is still what it was when this run started: of two concurrent runs
    into one directory, the second to finish is refused instead of silently replacing the first's output.
    """
    dest = Path(dest)
    if dest.exists() and not dest.is_dir():
        raise OutputDirectoryError(f"{dest} exists and is not a directory; give a directory to write into")
    dest = dest.absolute()
    if dest.exists():
        dest = dest.resolve()
    if dest == Path(dest.anchor) or dest == Path.home().absolute():
        raise OutputDirectoryError(f"{dest} is a file system root or your home directory; give a directory of its own")
    seen = ownership(dest, ours)
    dest.parent.mkdir(parents=True, exist_ok=True)
    _sweep_stale(dest)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}-new-{os.getpid()}-", dir=dest.parent))
    old: Path | None = None
    try:
        for rel, data in sorted(files.items()):
            if rel == _manifest.MANIFEST:
                raise InvalidArgumentError(f"{rel} is the manifest's own name; it cannot be an output file")
            path = tmp / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        if finish is not None:
            finish(tmp)
        (tmp / _manifest.MANIFEST).write_bytes(_manifest.of_directory(tmp, meta))
        tmp.chmod(0o755)
        with _ParentLock(dest.parent):
            if ownership(dest, ours) != seen:
                raise OutputDirectoryError(
                    f"{dest} was written by another run while this one worked; this run's output was discarded"
                )
            if dest.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{dest.name}-old-{os.getpid()}-", dir=dest.parent))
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
