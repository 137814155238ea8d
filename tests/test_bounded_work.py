"""Work has a budget and says how far it got; inputs that cannot be right are refused; the CLI's errors are honest."""

import io
import re

import numpy as np
import pytest
from conftest import error_lines

import twor_sym.cli as cli
from twor_sym import TwoR, models, simulate
from twor_sym.cli import main
from twor_sym.errors import BudgetExceededError, NonFiniteInputError

pytestmark = pytest.mark.usefixtures("runtime_path")


# ------------------------------------------------------------------------------------------------ simulate
def test_a_runaway_simulation_stops_at_its_step_budget_naming_it(monkeypatch):
    """Torques of 1e6 N m on the 2-R ran past 60 s before: the step budget (default MAX_STEPS) stops it."""
    import twor_sym.integrate as integrate

    arm = TwoR()
    monkeypatch.setattr(integrate, "MAX_STEPS", 3000)  # the default budget, made small for the test's time
    with pytest.raises(BudgetExceededError, match="budget of max_steps steps by t = .*raise max_steps") as info:
        simulate(arm, [0.1, 0.2], duration=1.0, torque=[1e6, -1e6])
    assert float(str(info.value).split("by t = ")[1].split(" s")[0]) < 1.0  # stopped early, at the time it reached
    with pytest.raises(BudgetExceededError):
        simulate(arm, [0.1, 0.2], duration=1.0, torque=[1e6, -1e6], max_steps=50)
    # an ordinary motion fits the budget it was given
    assert simulate(arm, [0.1, 0.2], duration=0.2, torque=[1.0, -1.0], max_steps=3000).t[-1] == pytest.approx(0.2)


@pytest.mark.parametrize(("duration", "dt"), [(1e9, 0.01), (1.0, 1e-12)])
def test_an_output_that_would_not_fit_in_memory_is_refused_before_any_is_taken(duration, dt):
    with pytest.raises(BudgetExceededError, match="over the budget max_samples = 10000000 .* raise max_samples"):
        simulate(TwoR(), [0.1, 0.2], duration=duration, dt=dt)


def test_the_sample_budget_counts_the_batch_and_can_be_raised():
    q0 = np.zeros((1000, 2))
    with pytest.raises(BudgetExceededError, match="x 1000 in the batch"):
        simulate(TwoR(), q0, duration=1.0, dt=0.0001, max_samples=1_000_000)
    out = simulate(TwoR(), [0.1, 0.2], duration=0.02, dt=0.01, max_samples=3)
    assert out.q.shape == (3, 2)


def test_simulate_reports_its_progress():
    seen = []
    simulate(TwoR(), [0.1, 0.2], duration=0.05, dt=0.01, progress=lambda t, total: seen.append((t, total)))
    assert [round(t, 9) for t, _ in seen] == [0.01, 0.02, 0.03, 0.04, 0.05] and {d for _, d in seen} == {0.05}


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "10"])
def test_a_budget_must_be_a_positive_integer(bad):
    with pytest.raises(ValueError, match="max_steps must be a positive integer"):
        simulate(TwoR(), [0.1, 0.2], duration=0.1, max_steps=bad)


# ------------------------------------------------------------------------------------------ poses and overflow
@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda T: T.__setitem__((slice(0, 3), slice(0, 3)), 2.0 * T[:3, :3]), "not orthonormal"),
        (lambda T: T.__setitem__((3, 3), 5.0), r"bottom row is \[0.0, 0.0, 0.0, 5.0\]"),
        (lambda T: T.__setitem__((slice(0, 3), 0), -T[:3, 0]), "determinant"),
    ],
)
def test_a_pose_that_is_not_a_rigid_transform_is_refused(change, message):
    arm = models.puma560()
    pose = arm.pose(np.array([0.1, -0.4, 0.3, 0.2, 0.5, -0.1]))
    bad = pose.copy()
    change(bad)
    with pytest.raises(ValueError, match=f"target is not a rigid transform: .*{message}"):
        arm.ik_numerical(bad)


def test_huge_inputs_that_overflow_are_refused_on_both_paths_not_returned_as_nan():
    arm = TwoR()
    q, ddq = np.array([0.3, 0.2]), np.array([0.5, 0.1])
    for dq in (np.array([1e300, 0.2]), [1e300, 0.2]):
        with pytest.raises(NonFiniteInputError, match=r"inverse_dynamics: the result overflowed .* 1e\+300"):
            arm.inverse_dynamics(q, dq, ddq)
    with pytest.raises(NonFiniteInputError, match="overflowed"):
        arm.inverse_dynamics(np.tile(q, (5, 1)), np.tile([1e300, 0.2], (5, 1)), np.tile(ddq, (5, 1)))
    assert np.isfinite(arm.inverse_dynamics(q, [1e3, 0.2], ddq)).all()


# ----------------------------------------------------------------------------------------------- the fast path
def test_lists_and_tuples_take_the_compiled_kernel_and_give_the_arrays_answer(runtime_path, monkeypatch):
    arm = TwoR()
    q, dq, ddq = [0.3, 0.2], (0.1, 0.2), [0.5, 1]
    expected = arm.inverse_dynamics(np.array(q), np.array(dq), np.array(ddq, dtype=float))
    import twor_sym.arm as arm_module

    calls = []
    original = arm_module.as_array
    monkeypatch.setattr(arm_module, "as_array", lambda *a, **k: calls.append(a[0]) or original(*a, **k))
    got = arm.inverse_dynamics(q, dq, ddq)
    np.testing.assert_array_equal(got, expected)
    assert type(got) is np.ndarray and got.shape == (2,)
    # compiled: the kernel converted the lists itself; on the NumPy path the validated path did
    assert (calls == []) == (runtime_path == "compiled")
    calls.clear()
    with pytest.raises(ValueError, match="last axis"):
        arm.inverse_dynamics([0.3, 0.2, 0.1], dq, ddq)  # a wrong length declines to the validated path
    assert calls
    calls.clear()
    # a bool is no float: the kernel leaves it to the validated path, which treats it as every caller sees it
    np.testing.assert_array_equal(arm.inverse_dynamics([True, 0.2], dq, ddq), arm.inverse_dynamics([1.0, 0.2], dq, ddq))
    assert calls[:3] == ["q", "dq", "ddq"]


# ---------------------------------------------------------------------------------------------- the command line
def test_an_internal_error_is_a_failure_with_its_traceback_under_debug(monkeypatch, capsys):
    def broken(args):
        np.zeros(2)[:] = [[1, 2], [3, 4]]  # a NumPy ValueError from deep inside: a bug, not the user's input

    monkeypatch.setattr(cli, "_cmd_export", broken)
    assert main(["export", "--format", "urdf"]) == 1
    err = capsys.readouterr().err
    assert "internal error: ValueError" in err and "not in your input" in err and "Traceback" not in err
    assert main(["--debug", "export", "--format", "urdf"]) == 1
    assert "Traceback" in capsys.readouterr().err


def test_an_unreachable_start_is_called_the_start(tmp_path, capsys):
    assert main(["plan", "--start", "5", "5", "--target", "0.8", "1.2", "--out", str(tmp_path / "o")]) == 2
    lines = error_lines(capsys.readouterr().err)
    assert len(lines) == 1 and "the start point (5, 5) is out of reach" in lines[0]
    assert main(["plan", "--target", "5", "5", "--out", str(tmp_path / "o")]) == 2
    assert "the target point (5, 5) is out of reach" in capsys.readouterr().err


def test_the_electrical_objective_takes_its_motors_and_eta_its_objectives(tmp_path, capsys, monkeypatch):
    import twor_sym.plan.postures as postures

    seen = {}

    def fake(arm, start, target, **options):
        seen.update(options)
        raise KeyboardInterrupt  # stop before solving: the options are what this test checks

    monkeypatch.setattr(postures, "compare_postures", fake)
    out = str(tmp_path / "o")
    argv = ["plan", "--target", "0.8", "1.2", "--out", out, "--objective", "electrical"]
    assert main(argv) == 2 and "needs --motor-r R1 R2" in capsys.readouterr().err
    assert main([*argv, "--motor-r", "0.5", "0.7", "--motor-k", "0.2", "0.3"]) == 130
    assert seen["motor"] == ((0.5, 0.7), (0.2, 0.3)) and seen["objective"] == "electrical"
    assert main([*argv, "--motor-r", "0.5", "0.7"]) == 2 and "give both" in capsys.readouterr().err
    regen = ["plan", "--target", "0.8", "1.2", "--out", out, "--objective", "regen"]
    assert main([*regen, "--eta", "0.3"]) == 130 and seen["eta"] == 0.3
    assert main([*regen, "--eta", "1.5"]) == 2 and "from 0 to 1" in capsys.readouterr().err
    assert main([*argv[:-1], "effort", "--eta", "0.3"]) == 2
    assert "applies to the regen and bus" in capsys.readouterr().err


def test_export_refuses_two_arms_at_once(tmp_path, capsys):
    assert main(["export", "--format", "urdf", "--model", "puma560", "--arm", str(tmp_path)]) == 2
    lines = error_lines(capsys.readouterr().err)
    assert len(lines) == 1 and "not both" in lines[0]


# ----------------------------------------------------------------------------------------------------- progress
class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_is_a_bar_on_a_terminal_lines_in_a_log_and_nothing_when_quiet():
    from twor_sym._progress import Progress

    tty = _Terminal()
    bar = Progress("twor-sym map", stream=tty)
    for done in range(1, 5):
        bar.advance(done, 4, "rows of targets")
    assert re.search(r"rows of targets: +\d+%\|", tty.getvalue())  # tqdm's bar
    assert tty.getvalue().endswith("rows of targets: 4 of 4\n")  # and, once it is closed, the line for the log
    log = io.StringIO()
    lines = Progress("twor-sym map", stream=log, every=3600.0)
    for done in range(1, 5):
        lines.advance(done, 4, "rows of targets")
    text = log.getvalue().splitlines()
    assert len(text) == 2 and text[0].endswith("rows of targets: 1 of 4") and text[1].endswith("4 of 4")
    quiet = io.StringIO()
    silent = Progress("twor-sym map", stream=quiet, quiet=True)
    silent.step("x")
    silent.advance(4, 4, "rows")
    assert quiet.getvalue() == ""


def test_derive_says_what_it_does_and_nothing_under_quiet(tmp_path, capsys):
    from test_output_safety import ARM

    (tmp_path / "arm.toml").write_text(ARM)
    assert main(["derive", str(tmp_path / "arm.toml"), "--out", str(tmp_path / "a"), "--no-compile"]) == 0
    err = capsys.readouterr().err
    # the numpy and casadi modules, the header, one part of one-sample functions, one of batch kernels, the glue,
    # the LaTeX equations and document
    assert "reading" in err and "deriving safe (2 joints" in err and "rendered 8 files" in err
    assert main(["derive", str(tmp_path / "arm.toml"), "--out", str(tmp_path / "b"), "--no-compile", "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_compiling_says_each_file_it_compiles_and_how(tmp_path, capsys, monkeypatch):
    from test_output_safety import ARM

    from twor_sym._compile import compiler

    if compiler() is None:
        pytest.skip("no C compiler: install gcc (apt-get install gcc libc6-dev)")
    monkeypatch.setenv("TWOR_SYM_CACHE", str(tmp_path / "cache"))
    (tmp_path / "arm.toml").write_text(ARM)
    assert main(["derive", str(tmp_path / "arm.toml"), "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "compiling the generated C of safe (2 files" in err and "quick; " in err
    assert "compiled safe_part1.c (" in err and "-O1 -ffast-math" in err
    assert "compiled safe_packed1.c (" in err and "-O3 -ffast-math -std=c99 -DSAFE_NO_CLONES" in err
    assert "[3/3]" in err and "compiled _fast_safe" in err
    # the same C again, in another directory, at the same optimisation: every object from the cache
    assert main(["derive", str(tmp_path / "arm.toml"), "--out", str(tmp_path / "b")]) == 0
    err = capsys.readouterr().err
    assert err.count("from the cache") == 3
    # full: other flags, so compiled again (the batch kernels with their clones)
    assert main(["derive", str(tmp_path / "arm.toml"), "--out", str(tmp_path / "c"), "--optimise", "full"]) == 0
    err = capsys.readouterr().err
    assert "from the cache" in err and err.count("from the cache") == 1  # the glue's flags do not change
    assert "compiled safe_packed1.c (" in err and "-DSAFE_NO_CLONES" not in err and "(full)" in err


def test_an_infeasible_torque_limit_is_named_as_such_not_as_the_effort_starts_status():
    from twor_sym.plan import plan_motion

    with pytest.raises(ValueError, match=r"least-effort motion, which could not be found .*tau_max = \[0.5, 0.5\] N m"):
        plan_motion(TwoR(), [0.0, 0.0], [0.8, 0.6], duration=1.0, objective="positive-work", tau_max=[0.5, 0.5])


@pytest.mark.parametrize("quiet", [False, True])
def test_plan_and_map_say_what_they_do_unless_quiet(tmp_path, capsys, monkeypatch, quiet):
    import twor_sym.plan.postures as postures

    def stop(*args, **options):
        raise KeyboardInterrupt  # the stage line comes before the solve; the solve is not what is tested

    monkeypatch.setattr(postures, "compare_postures", stop)
    flag = ["--quiet"] if quiet else []
    assert main(["plan", "--target", "0.8", "1.2", "--out", str(tmp_path / "p"), *flag]) == 130
    err = capsys.readouterr().err
    assert ("solving the positive-work move of elbow up, elbow down" in err) != quiet
    assert main(["map", "--points", "2", "--quintic-only", "--workers", "1", "--out", str(tmp_path / "m"), *flag]) == 0
    err = capsys.readouterr().err
    assert ("rows of targets: 2 of 2" in err) != quiet
