"""The manifest of a directory that twor-sym wrote: which files it wrote there, and their SHA-256 hashes.

Every output directory (``twor-sym derive``, ``paper``, ``plan``, ``map``, ``identify``, ``python -m derive``)
holds ``twor-sym-manifest.json``, written last, listing every other file of the directory with its hash. It
serves two checks:

* **ownership** (``twor_sym._io.write_directory``): a directory is replaced only if it is absent, empty, or
  holds a valid manifest and no file that the manifest does not list (``__pycache__`` folders aside), so that a
  command never deletes what it did not write;
* **integrity** (``twor_sym.backends``): a generated arm is loaded only if its modules are the bytes the
  derivation wrote, and its compiled extension only if it is the one built from them.

The manifest is deterministic (sorted keys, no time stamps), so a shipped ``generated/`` stays byte-identical from
one derivation to the next. Only the standard library is used: the runtime and the derivation both read it.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from twor_sym.errors import TworSymError

MANIFEST = "twor-sym-manifest.json"
WRITER = "twor-sym"
FORMAT = 1
# Folders the interpreter may add to a directory it imports from; never listed, never a reason to refuse.
IGNORED_DIRS = frozenset({"__pycache__"})


class ManifestError(TworSymError):
    """A directory's manifest is missing, malformed, or does not match the files beside it."""


def digest(data: bytes) -> str:
    """The SHA-256 of ``data``, as lower-case hex."""
    return hashlib.sha256(data).hexdigest()


def file_digest(path: Path) -> str:
    """The SHA-256 of the file at ``path``."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def listing(directory: Path) -> list[str]:
    """Every file (and symbolic link) under ``directory``, relative, POSIX-style, sorted; the manifest excluded.

    Symbolic links are listed, not followed, so a link to a user's folder counts as one entry that the manifest
    must name.
    """
    found: list[str] = []
    for root, dirs, files in os.walk(directory, followlinks=False):
        rel_root = Path(root).relative_to(directory)
        dirs[:] = sorted(d for d in dirs if d not in IGNORED_DIRS or os.path.islink(os.path.join(root, d)))
        for d in dirs:
            if os.path.islink(os.path.join(root, d)):
                found.append((rel_root / d).as_posix())
        dirs[:] = [d for d in dirs if not os.path.islink(os.path.join(root, d))]
        for name in files:
            rel = (rel_root / name).as_posix()
            if rel != MANIFEST:
                found.append(rel)
    return sorted(found)


def render(files: Mapping[str, str], meta: Mapping[str, Any] | None = None) -> bytes:
    """The manifest's bytes for ``files`` (relative path -> SHA-256) and ``meta`` (JSON-safe, e.g. the source)."""
    body = {"written_by": WRITER, "format": FORMAT, "meta": dict(meta or {}), "files": dict(sorted(files.items()))}
    return (json.dumps(body, indent=1, sort_keys=True, ensure_ascii=True) + "\n").encode("ascii")


def of_directory(directory: Path, meta: Mapping[str, Any] | None = None) -> bytes:
    """The manifest of every file now in ``directory`` (to be written there last)."""
    return render({rel: file_digest(directory / rel) for rel in listing(directory)}, meta)


def read(directory: Path) -> dict[str, Any] | None:
    """The manifest of ``directory``, or ``None`` when it has none; a malformed one is a ``ManifestError``."""
    path = directory / MANIFEST
    if not path.exists() and not path.is_symlink():
        return None
    if path.is_symlink() or not path.is_file():
        raise ManifestError(f"{path}: not a regular file; a twor-sym manifest is one")
    try:
        data = json.loads(path.read_bytes().decode("ascii"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ManifestError(f"{path}: not a twor-sym manifest ({exc})") from None
    files = data.get("files") if isinstance(data, dict) else None
    if (
        not isinstance(data, dict)
        or data.get("written_by") != WRITER
        or data.get("format") != FORMAT
        or not isinstance(files, dict)
        or not all(isinstance(k, str) and isinstance(v, str) and len(v) == 64 for k, v in files.items())
        or not isinstance(data.get("meta", {}), dict)
    ):
        raise ManifestError(f"{path}: not a twor-sym manifest of format {FORMAT}")
    return data


def problems(directory: Path, manifest: Mapping[str, Any] | None = None) -> dict[str, str]:
    """What differs between ``directory`` and its manifest: ``{relative path: what}``; empty when they agree."""
    manifest = read(directory) if manifest is None else manifest
    if manifest is None:
        return {MANIFEST: "missing"}
    listed: dict[str, str] = manifest["files"]
    found: dict[str, str] = {}
    present = set(listing(directory))
    for rel, expected in sorted(listed.items()):
        path = directory / rel
        if rel not in present:
            found[rel] = "missing"
        elif path.is_symlink() or not path.is_file():
            found[rel] = "not a regular file"
        elif file_digest(path) != expected:
            found[rel] = "changed since it was written (its SHA-256 differs from the manifest's)"
    for rel in sorted(present - set(listed)):
        found[rel] = "not written by twor-sym (the manifest does not list it)"
    return found
