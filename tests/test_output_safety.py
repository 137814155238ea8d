"""A user's files are safe: output directories are ours or refused, and a loaded arm is the arm that was derived.

Each test is one of the hostile cases of issue 30, and each failed before the fix (the writer deleted a non-empty
``--out``, a copied-in extension was loaded, a re-derive in process returned the old arm, ...).
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import error_lines

from twor_sym import _io, _manifest
from twor_sym.cli import main
from twor_sym.errors import GeneratedCodeError
from twor_sym.models import load

ARM = """
name = "safe"
title = "A two-joint arm for the safety tests"

[[joint]]
a = 0.4
mass = { symbol = "m1", value = 1.0 }
com = [-0.2, 0.0, 0.0]
inertia = { xx = 0.005, yy = 0.006, zz = 0.01 }

[[joint]]
a = 0.3
alpha = { deg = 90 }
mass = 0.7
com = [-0.15, 0.02, 0.0]
inertia = { xx = 0.001, yy = 0.002, zz = 0.002 }
"""
Q = np.array([0.3, -0.7])
DQ = np.array([0.5, 1.1])
DDQ = np.array([-0.4, 0.9])


def _user_files(directory: Path) -> dict[str, bytes]:
    return {str(p.relative_to(directory)): p.read_bytes() for p in directory.rglob("*") if p.is_file()}


# ---------------------------------------------------------------------------------------------- the writer
def test_a_directory_of_the_users_files_is_refused_and_left_as_it_was(tmp_path, capsys):
    """``derive --out .`` in a folder of one's own files: refused in one line before any work; nothing changes."""
    work = tmp_path / "mywork"
    work.mkdir()
    (work / "arm.toml").write_text(ARM)
    (work / "notes.txt").write_text("mine\n")
    (work / "data").mkdir()
    (work / "data" / "run.csv").write_text("t,q1\n")
    before = _user_files(work)
    cwd = os.getcwd()
    os.chdir(work)
    try:
        assert main(["derive", "arm.toml", "--out", "."]) == 2
    finally:
        os.chdir(cwd)
    err = capsys.readouterr().err
    lines = error_lines(err)
    assert len(lines) == 1 and "twor-sym did not write it" in lines[0] and "arm.toml" in lines[0], err
    assert "deriving" not in err  # refused before the derivation started
    assert _user_files(work) == before and sorted(os.listdir(tmp_path)) == ["mywork"]


@pytest.mark.parametrize("command", ["paper", "identify", "plan", "map"])
def test_every_writing_command_refuses_a_foreign_directory_before_working(tmp_path, capsys, command):
    out = tmp_path / "out"
    out.mkdir()
    (out / "precious.txt").write_text("keep me\n")
    argv = {
        "paper": ["paper", "--out", str(out)],
        "identify": ["identify", "--synthetic", "--out", str(out)],
        "plan": ["plan", "--target", "0.8", "1.2", "--out", str(out)],
        "map": ["map", "--points", "2", "--quintic-only", "--out", str(out)],
    }[command]
    assert main(argv) == 2
    lines = error_lines(capsys.readouterr().err)
    assert len(lines) == 1 and "precious.txt" in lines[0] and "nothing was written" in lines[0]
    assert (out / "precious.txt").read_text() == "keep me\n" and os.listdir(out) == ["precious.txt"]


def test_a_directory_twor_sym_wrote_is_replaced_unless_a_file_was_added(tmp_path):
    dest = tmp_path / "out"
    _io.write_directory({"a.txt": b"1\n", "sub/b.txt": b"2\n"}, dest)
    manifest = json.loads((dest / _manifest.MANIFEST).read_text())
    assert manifest["written_by"] == "twor-sym" and set(manifest["files"]) == {"a.txt", "sub/b.txt"}
    assert manifest["files"]["a.txt"] == _manifest.digest(b"1\n")
    (dest / "__pycache__").mkdir()  # what an import leaves is no reason to refuse
    _io.write_directory({"c.txt": b"3\n"}, dest)  # ours: replaced whole, no stale file of the first run
    assert sorted(_manifest.listing(dest)) == ["c.txt"]
    (dest / "added.txt").write_text("the user's\n")
    with pytest.raises(_io.OutputDirectoryError, match=r"added\.txt"):
        _io.write_directory({"c.txt": b"4\n"}, dest)
    assert (dest / "added.txt").exists() and (dest / "c.txt").read_bytes() == b"3\n"
    os.unlink(dest / "added.txt")
    link_target = tmp_path / "elsewhere"
    link_target.mkdir()
    (link_target / "x").write_text("x")
    os.symlink(link_target, dest / "link")  # a link to the user's folder is not ours either
    with pytest.raises(_io.OutputDirectoryError, match="link"):
        _io.write_directory({"c.txt": b"4\n"}, dest)
    os.unlink(dest / "link")
    (dest / _manifest.MANIFEST).write_text("{not json")
    with pytest.raises(_io.OutputDirectoryError, match="cannot read as its manifest"):
        _io.write_directory({"c.txt": b"4\n"}, dest)
    (dest / _manifest.MANIFEST).write_text(json.dumps({"written_by": "someone else", "format": 1, "files": {}}))
    with pytest.raises(_io.OutputDirectoryError, match="cannot read as its manifest"):
        _io.write_directory({"c.txt": b"4\n"}, dest)
    assert (link_target / "x").read_text() == "x"


def test_an_empty_or_absent_directory_is_written_and_a_file_or_root_refused(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    _io.write_directory({"a": b"1"}, empty)
    _io.write_directory({"a": b"1"}, tmp_path / "new" / "deeper")
    assert (tmp_path / "new" / "deeper" / "a").read_bytes() == b"1"
    (tmp_path / "file").write_text("x")
    with pytest.raises(_io.OutputDirectoryError, match="not a directory"):
        _io.write_directory({"a": b"1"}, tmp_path / "file")
    with pytest.raises(_io.OutputDirectoryError, match="root"):
        _io.write_directory({"a": b"1"}, Path("/"))


def test_a_link_to_a_directory_is_written_through_and_a_broken_link_refused(tmp_path):
    real = tmp_path / "real"
    _io.write_directory({"a": b"1"}, real)
    os.symlink(real, tmp_path / "link")
    _io.ownership((tmp_path / "link").absolute())  # the CLI's early check agrees with the writer
    _io.write_directory({"b": b"2"}, tmp_path / "link")
    assert (tmp_path / "link").is_symlink() and _manifest.listing(real) == ["b"]
    os.symlink(tmp_path / "nowhere", tmp_path / "broken")
    with pytest.raises(_io.OutputDirectoryError, match="broken symbolic link"):
        _io.write_directory({"b": b"2"}, tmp_path / "broken")
    assert (tmp_path / "broken").is_symlink()


def _siblings(tmp_path: Path) -> list[str]:
    return sorted(os.listdir(tmp_path))


def test_an_interrupted_run_leaves_nothing_behind(tmp_path):
    dest = tmp_path / "out"
    _io.write_directory({"a": b"old"}, dest)

    def interrupted(_: Path) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _io.write_directory({"a": b"new"}, dest, interrupted)
    assert _siblings(tmp_path) == ["out"] and (dest / "a").read_bytes() == b"old"


def test_sigterm_ends_a_command_with_its_temporary_files_removed(tmp_path, capsys, monkeypatch):
    """``kill PID`` during the compile step: exit 130, no hidden ``.out-new-*`` directory, the old output kept."""
    (tmp_path / "arm.toml").write_text(ARM)
    out = tmp_path / "out"
    assert main(["derive", str(tmp_path / "arm.toml"), "--out", str(out), "--no-compile", "--quiet"]) == 0
    kept = _user_files(out)
    import twor_sym._compile as compile_module

    def killed(*args: object) -> str:
        os.kill(os.getpid(), signal.SIGTERM)
        raise AssertionError("SIGTERM did not stop the run")

    monkeypatch.setattr(compile_module, "compile_into_tree", killed)
    changed = tmp_path / "changed.toml"
    changed.write_text(ARM.replace("mass = 0.7", "mass = 0.8"))
    assert main(["derive", str(changed), "--out", str(out), "--quiet"]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert _siblings(tmp_path) == ["arm.toml", "changed.toml", "out"] and _user_files(out) == kept
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handler is the command's only


def test_a_killed_runs_temporaries_are_swept_by_the_next_run_but_a_live_ones_are_not(tmp_path):
    dest = tmp_path / "out"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / f".out-new-{dead.stdout.strip()}-abc123"
    stale.mkdir()
    (stale / "half").write_text("x")
    live = tmp_path / f".out-new-{os.getppid()}-def456"  # our parent is alive: its run may still be under way
    live.mkdir()
    _io.write_directory({"a": b"1"}, dest)
    assert not stale.exists() and live.exists()


def test_of_two_concurrent_runs_the_later_is_refused_instead_of_replacing_the_first(tmp_path):
    dest = tmp_path / "out"

    def another_run_meanwhile(_: Path) -> None:
        _io.write_directory({"theirs": b"first"}, dest)

    with pytest.raises(_io.OutputDirectoryError, match="written by another run while this one worked"):
        _io.write_directory({"mine": b"second"}, dest, another_run_meanwhile)
    assert _manifest.listing(dest) == ["theirs"] and _siblings(tmp_path) == ["out"]


# ------------------------------------------------------------------------------------ the loaded arm is the derived arm
@pytest.fixture(scope="module")
def derived(tmp_path_factory):
    """Two different arms of the same name, each derived and compiled: ``a`` and ``b``."""
    root = tmp_path_factory.mktemp("derived")
    (root / "a.toml").write_text(ARM)
    (root / "b.toml").write_text(ARM.replace("mass = 0.7", "mass = 1.9"))
    for name in ("a", "b"):
        assert main(["derive", str(root / f"{name}.toml"), "--out", str(root / name), "--quiet"]) == 0
    return root


def _copy(derived: Path, name: str, to: Path) -> Path:
    shutil.copytree(derived / name, to)
    return to


def test_an_extension_copied_in_from_another_derivation_is_never_loaded(derived, tmp_path, capsys):
    """The `.so` is git-ignored, so a checkout keeps an old one beside re-derived modules: it must not answer."""
    b = _copy(derived, "b", tmp_path / "b")
    reference = load(derived / "b").inverse_dynamics(Q, DQ, DDQ)
    other = load(derived / "a").inverse_dynamics(Q, DQ, DDQ)
    assert np.abs(reference - other).max() > 1e-3  # the two arms differ where the test looks
    extension = next(b.glob("_fast_safe*"))
    shutil.copyfile(next((derived / "a").glob("_fast_safe*")), extension)
    with pytest.warns(RuntimeWarning, match="not the extension built from this derivation"):
        arm = load(b)
    assert not arm.compiled
    np.testing.assert_allclose(arm.inverse_dynamics(Q, DQ, DDQ), reference, rtol=1e-13, atol=1e-13)
    assert main(["derive", str(derived / "b.toml"), "--out", str(b), "--check"]) == 1
    assert "changed since it was written" in capsys.readouterr().out
    assert main(["derive", str(derived / "b.toml"), "--out", str(b), "--quiet"]) == 0  # rebuilt, not "up to date"
    rebuilt = load(b)
    assert rebuilt.compiled
    np.testing.assert_allclose(rebuilt.inverse_dynamics(Q, DQ, DDQ), reference, rtol=1e-13, atol=1e-13)


def test_an_unlisted_extension_in_an_uncompiled_directory_is_rebuilt_not_refused(derived, tmp_path):
    """Derived without a compiler, then an extension appears there (a copy, a checkout): it is ours to rebuild."""
    out = tmp_path / "nocc"
    assert main(["derive", str(derived / "b.toml"), "--out", str(out), "--no-compile", "--quiet"]) == 0
    shutil.copyfile(next((derived / "a").glob("_fast_safe*")), out / next((derived / "a").glob("_fast_safe*")).name)
    with pytest.warns(RuntimeWarning, match="not the one derived with these modules"):
        assert not load(out).compiled
    assert main(["derive", str(derived / "b.toml"), "--out", str(out), "--quiet"]) == 0
    arm = load(out)
    assert arm.compiled
    np.testing.assert_allclose(
        arm.inverse_dynamics(Q, DQ, DDQ), load(derived / "b").inverse_dynamics(Q, DQ, DDQ), rtol=1e-13, atol=1e-13
    )
    (out / "notes.txt").write_text("mine")  # any other unlisted file is still refused
    with pytest.raises(_io.OutputDirectoryError, match="notes.txt"):
        _io.ownership(out, frozenset({next(out.glob("_fast_safe*")).name}))


def test_a_truncated_extension_is_not_loaded_and_crashes_nothing(derived, tmp_path):
    b = _copy(derived, "b", tmp_path / "b")
    extension = next(b.glob("_fast_safe*"))
    extension.write_bytes(extension.read_bytes()[:4096])
    code = (
        "import warnings, numpy as np, twor_sym\n"
        "warnings.simplefilter('ignore')\n"
        f"arm = twor_sym.load({str(b)!r})\n"
        "print(arm.compiled, arm.inverse_dynamics(np.zeros(2), np.zeros(2), np.zeros(2)).shape)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr  # a bus error (exit 135) before the fix
    assert run.stdout.split() == ["False", "(2,)"]


@pytest.mark.parametrize("damage", ["truncated", "edited", "from the other arm", "missing"])
@pytest.mark.parametrize("module", ["safe_numpy.py", "safe_casadi.py"])
def test_a_damaged_module_is_refused_in_one_line_naming_it(derived, tmp_path, damage, module):
    b = _copy(derived, "b", tmp_path / "b")
    path = b / module
    if damage == "truncated":
        path.write_bytes(path.read_bytes()[:1000])
    elif damage == "edited":
        path.write_text(path.read_text().replace("def ", "def _", 1))
    elif damage == "from the other arm":
        shutil.copyfile(derived / "a" / module, path)
    else:
        path.unlink()
    with pytest.raises(GeneratedCodeError) as info:
        load(b)
    message = str(info.value)
    assert str(path) in message and "\n" not in message and "derive the arm again" in message


def test_a_directory_without_a_manifest_is_refused(derived, tmp_path):
    b = _copy(derived, "b", tmp_path / "b")
    (b / _manifest.MANIFEST).unlink()
    with pytest.raises(GeneratedCodeError, match="not written by `twor-sym derive`"):
        load(b)


def test_a_stale_pycache_cannot_stand_in_for_the_module(derived, tmp_path):
    """The module runs from the bytes checked against the manifest, never from a cached compilation."""
    b = _copy(derived, "b", tmp_path / "b")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        load(b)
    assert not (b / "__pycache__").exists()


def test_re_deriving_a_loaded_directory_gives_the_new_arm_in_the_same_process(derived, tmp_path):
    """load(D); derive a changed arm into D; load(D): the new arm on both paths (the old one came back before)."""
    out = _copy(derived, "a", tmp_path / "mine")
    first = load(out)
    assert first.compiled
    old = first.inverse_dynamics(Q, DQ, DDQ)
    assert main(["derive", str(derived / "b.toml"), "--out", str(out), "--quiet"]) == 0
    second = load(out)
    assert second.compiled
    new = load(derived / "b").inverse_dynamics(Q, DQ, DDQ)
    np.testing.assert_allclose(second.inverse_dynamics(Q, DQ, DDQ), new, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(second.model.numpy.inverse_dynamics(Q, DQ, DDQ, second.params), new, rtol=1e-13)
    assert np.abs(new - old).max() > 1e-3
    np.testing.assert_allclose(first.inverse_dynamics(Q, DQ, DDQ), old, rtol=1e-13)  # the first arm is unchanged


def test_the_shipped_generated_tree_carries_a_manifest_that_matches_it():
    from conftest import REPO

    generated = REPO / "generated"
    assert _manifest.problems(generated) == {}
    listed = json.loads((generated / _manifest.MANIFEST).read_text())["files"]
    assert {"twor_numpy.py", "puma560_part1.c", "puma560_packed1.c", "latex/panda_document.tex"} <= set(listed)
