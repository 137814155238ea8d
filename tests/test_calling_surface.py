"""The calling surface of every arm and both paths (``calling_surface.py``, run in a child process so that a
crash fails this test instead of killing the run), the reach verdicts at the boundary, and the command line."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import error_lines

from twor_sym import TwoR
from twor_sym.cli import main

HERE = Path(__file__).resolve().parent


def test_every_method_every_layout_both_paths():
    run = subprocess.run(
        [sys.executable, str(HERE / "calling_surface.py")],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "PYTHONPATH": str(HERE.parent)},
    )
    assert run.returncode == 0, f"the child process failed (a crash?): {run.returncode}\n{run.stderr[-3000:]}"
    result = json.loads(run.stdout.strip().splitlines()[-1])
    assert result["cases"] > 4000
    assert (result["wrong"], result["tracebacks"], result["mismatches"]) == (0, 0, 0), result["problems"]


@pytest.mark.parametrize("relative", [1e-9, 1e-12, 1e-15])
def test_reach_verdicts_are_one_answer_wherever_they_are_computed(relative):
    """Just inside and just outside both reach boundaries: single call, batch (vectorised loop), NumPy path."""
    arm = TwoR(l1=1.0, l2=0.6)
    rng = np.random.default_rng(17)
    heading = rng.uniform(-np.pi, np.pi, 3000)
    for radius in (1.6, 0.4):
        for sign in (-1.0, 1.0):
            r = radius * (1 + sign * relative * rng.uniform(0.5, 1.5, heading.size))
            p = np.stack([r * np.cos(heading), r * np.sin(heading)], axis=-1)
            batch = arm.reachable(p)
            single = np.array([arm.reachable(x) for x in p])
            numpy = arm.model.numpy.reach_margin(p, arm.params) >= 0
            np.testing.assert_array_equal(batch, single)
            np.testing.assert_array_equal(batch, numpy)
            if relative == 1e-9:  # beyond the 1e-12 tolerance: the verdict is the geometry's
                inside = (sign < 0) == (radius > 1.0)
                assert batch.all() if inside else not batch.any()


def _json(path: Path, text: str) -> str:
    path.write_text(text)
    return str(path)


def _cli_cases(tmp: Path) -> list[tuple[list[str], int, str]]:
    afile = tmp / "a_file.txt"
    afile.write_text("x")
    deep = "[" * 100_000 + "]" * 100_000
    return [
        (["export", "--format", "urdf", "-o", str(tmp)], 2, "must name a file"),
        (["export", "--format", "urdf", "-o", str(afile / "arm.urdf")], 1, "failed"),
        (["export", "--format", "urdf", "-o", ""], 2, "must name a file"),
        (["export", "--format", "mjcf", "--model", "puma560"], 2, "triangle inequality"),
        (["export", "--format", "urdf", "--model", "puma560", "--l1", "2"], 2, "cannot be used with --model"),
        (["paper", "--out", str(afile)], 2, "is not a directory"),
        (["paper", "--out", str(tmp / "p1"), "--target", "2", "0"], 2, "is the start point"),
        (["paper", "--out", str(tmp / "p2"), "--target", "5", "0"], 2, "out of reach"),
        (["paper", "--out", str(tmp / "p3"), "--target", "1", "1", "--start", "9", "9"], 2, "the start point"),
        (["paper", "--out", str(tmp / "p4"), "--step", "1e-9"], 2, "at most 1e6"),
        (["paper", "--out", str(tmp / "p5"), "--target", "1", "1", "--duration", "1e7"], 2, "--duration"),
        (["paper", "--out", str(tmp / "p6"), "--step", "nan"], 2, "--step"),
        (["paper", "--out", str(tmp / "p7"), "--trajectory", _json(tmp / "deep.json", deep)], 2, "cannot read"),
        (
            [
                "paper",
                "--out",
                str(tmp / "p8"),
                "--trajectory",
                _json(tmp / "zero.json", '{"duration": 0, "elbow_up": [[0], [0]], "elbow_down": [[0], [0]]}'),
            ],
            2,
            "duration",
        ),
        (
            [
                "paper",
                "--out",
                str(tmp / "p9"),
                "--trajectory",
                _json(tmp / "bad.json", '{"elbow_up": [[1e400], [0]], "elbow_down": [[0], [0]]}'),
            ],
            2,
            "not finite",
        ),
        (["paper", "--out", str(tmp / "p10"), "--trajectory", str(tmp / "missing.json")], 2, "missing.json"),
        (["paper", "--out", str(tmp / "p11"), "--deg"], 2, "--deg applies"),
        (["verify", "--samples", "0"], 2, "is not from 1 to 100000"),
        (["verify", "--lc2", "0", "--I2", "0"], 2, "not positive definite"),
        (["verify", "--l1", "1e-160"], 2, "outside the supported magnitudes"),
        (["derive", str(tmp / "missing.toml"), "--out", str(tmp / "d")], 2, "cannot read the description file"),
        (["derive", _json(tmp / "bad.toml", "name = 3"), "--out", str(tmp / "d")], 2, "name"),
        (["nonsense"], 2, "invalid choice"),
        (["plan", "--target", "1", "1", "--end-velocity", "sideways", "--out", str(tmp / "q")], 2, "'paper', 'rest'"),
    ]


# What an option's value is, in --help: a count, seconds, a point's coordinates, torques, a path, a name, or an SI unit.
METAVARS = {
    "N",
    "S",
    "X",
    "Y",
    "T1",
    "T2",
    "ETA",
    "R1",
    "R2",
    "K1",
    "K2",
    "DIR",
    "FILE",
    "ARM",
    "NAME",
    "ADDRESS",
    "LINK",
    "JOINT=VALUE",
    "TOL",
    "m",
    "kg",
    "kg m^2",
    "m/s^2",
    "rad",
    "deg",
}


def _options():
    """Every (subcommand, option) of ``twor-sym``'s parser."""
    import argparse

    from twor_sym.cli import build_parser

    [sub] = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)]
    return [(name, action) for name, parser in sub.choices.items() for action in parser._actions]


def test_every_option_says_what_it_takes_in_its_help():
    """``--help`` documents every option, and an option that takes a value shows what (its unit, ``N``, ``FILE``, its
    choices), never argparse's stand-in of the option's name in capitals; a numeric default has a numeric type."""
    for name, action in _options():
        assert action.help, (name, action.option_strings)
        if action.option_strings and action.nargs != 0:
            assert action.metavar is not None or action.choices is not None, (name, action.option_strings)
            shown = action.metavar if isinstance(action.metavar, tuple) else (action.metavar,)
            assert set(shown) <= METAVARS | {None}, (name, action.option_strings, action.metavar)
        if isinstance(action.default, (int, float)) and not isinstance(action.default, bool):
            # a number given on the command line arrives as a number, not as its text
            assert action.type is not None and isinstance(action.type("7"), (int, float)), (name, action.dest)


def test_the_command_line_answers_bad_invocations_in_one_line(tmp_path, capsys):
    for argv, code, message in _cli_cases(tmp_path):
        try:
            got = main(argv)
        except SystemExit as exc:  # argparse's own usage errors
            got = exc.code
        err = capsys.readouterr().err
        assert got == code, (argv, got, err)
        assert "Traceback" not in err, (argv, err)
        if message:
            assert message in err, (argv, err)
        assert len(error_lines(err)) == 1, (argv, err)


class _Doubled(TwoR):
    def fk(self, q):
        return 2 * super().fk(q)


def _fk_of(arm_and_q):
    arm, q = arm_and_q
    return arm.fk(q)


def test_compiled_methods_are_ordinary_methods():
    import inspect
    import multiprocessing
    import pickle

    arm = TwoR()
    assert list(inspect.signature(arm.fk).parameters) == ["q"]
    assert list(inspect.signature(arm.forward_dynamics).parameters) == ["q", "dq", "tau"]
    assert arm.fk.__doc__ == TwoR.fk.__doc__ and arm.fk.__name__ == "fk" and arm.fk.__self__ is arm
    np.testing.assert_allclose(pickle.loads(pickle.dumps(arm.fk))([0.1, 0.2]), arm.fk([0.1, 0.2]), rtol=0, atol=0)
    sub = _Doubled()
    np.testing.assert_allclose(sub.fk([0.0, 0.0]), [4.0, 0.0])
    again = pickle.loads(pickle.dumps(sub))
    assert type(again) is _Doubled and again == sub
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        out = pool.map(_fk_of, [(arm, [0.0, 0.0]), (arm, [0.3, 0.4])])
    np.testing.assert_allclose(out, arm.fk([[0.0, 0.0], [0.3, 0.4]]))


def test_the_paper_arms_options_build_the_arm_the_constructor_builds():
    """`--l1 1.5 --m2 3` on the paper, plan and map commands: the options given, the paper's values for the rest."""
    import argparse

    from twor_sym import TwoR
    from twor_sym.cli.options import paper_arm

    assert paper_arm(argparse.Namespace(l1=1.5, m2=3.0, lc1=None)) == TwoR(l1=1.5, m2=3.0)
    assert paper_arm(argparse.Namespace(l1=1.5, m2=3.0, lc1=None)) != TwoR(l1=1.5)
    assert paper_arm(argparse.Namespace()) == TwoR()
