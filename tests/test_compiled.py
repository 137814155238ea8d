"""The compiled path (the generated C, built at install) is the default and agrees with the NumPy path."""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import random_parameters
from numpy.testing import assert_allclose
from twor_sym._generated import twor_numpy as gen

from twor_sym import NonFiniteInputError, TwoR, backends, models

fast = backends.fast_module(warn=False)


def test_the_extension_is_built_and_used_by_default():
    assert fast is not None, "twor_sym._fast_twor was not built: is a C compiler installed?"
    assert TwoR().compiled


def _args(rng, name, count, params):
    """Random inputs of ``name``; targets ``p`` are reachable (the forward kinematics of random angles)."""
    fn = getattr(gen, name)
    names = fn.__code__.co_varnames[: fn.__code__.co_argcount]
    shape = () if count is None else (count,)
    out = []
    for a in names:
        state = rng.uniform(-1.5, 1.5, (*shape, 2))
        out.append(params if a == "params" else gen.fk(state, params) if a == "p" else state)
    return out


@pytest.mark.parametrize("name", gen.FUNCTIONS)
@pytest.mark.parametrize("count", [None, 1, 7, 1000])
def test_compiled_equals_numpy(name, count, rng):
    params = TwoR(**random_parameters(rng)).params
    args = _args(rng, name, count, params)
    ref = getattr(gen, name)(*args)
    out = getattr(fast, name)(*args)
    assert out is not NotImplemented
    assert np.shape(out) == ref.shape
    assert_allclose(out, ref, rtol=1e-12, atol=1e-12 * max(np.abs(ref).max(), 1.0))


def test_declines_what_it_cannot_take_fast(rng):
    q, dq, ddq, p = rng.uniform(-1, 1, (4, 2))
    params = TwoR().params
    assert fast.inverse_dynamics([0.1, 0.2], dq, ddq, params) is NotImplemented  # a list
    assert fast.inverse_dynamics(q.astype(np.float32), dq, ddq, params) is NotImplemented
    assert fast.inverse_dynamics(np.zeros((3, 2)), np.zeros((1, 2)), np.zeros((3, 2)), params) is NotImplemented
    assert fast.inverse_dynamics(np.zeros((4, 2))[::2], np.zeros((2, 2)), np.zeros((2, 2)), params) is NotImplemented
    assert fast.inverse_dynamics(np.array([np.nan, 0.0]), dq, ddq, params) is NotImplemented
    assert fast.inverse_dynamics(q, dq, np.array([0.0, np.inf]), params) is NotImplemented
    with pytest.raises(TypeError, match=r"takes 4 arguments \(q, dq, ddq, params\)"):
        fast.inverse_dynamics(q, dq, params)
    # inverse kinematics declines a batch with any unreachable target, so that the validated path names it
    assert fast.ik_elbow_up(np.array([[1.0, 0.5], [2.5, 0.0]]), params) is NotImplemented
    assert fast.ik_elbow_up(np.array([[1.0, 0.5], [2.0, 0.0]]), params) is not NotImplemented


def test_runtime_falls_back_with_the_same_numbers_and_errors(rng):
    arm = TwoR(**random_parameters(rng))
    q = rng.uniform(-2, 2, (6, 2))
    ref = gen.mass_matrix(q, arm.params)
    assert_allclose(arm.mass_matrix(q.tolist()), ref, rtol=1e-12)  # lists
    assert_allclose(arm.mass_matrix(q[::2]), ref[::2], rtol=1e-12)  # strided
    tau = arm.inverse_dynamics(q, np.zeros(2), np.zeros((6, 2)))  # broadcast dq
    assert_allclose(tau, gen.inverse_dynamics(q, np.zeros(2), np.zeros((6, 2)), arm.params), rtol=1e-12)
    with pytest.raises(NonFiniteInputError, match=r"q contains NaN or inf at index \(3, 1\)"):
        q[3, 1] = np.nan
        arm.mass_matrix(q)


def test_without_the_extension_the_numpy_path_runs_and_says_so_once():
    code = (
        "import sys, warnings\n"
        "sys.modules['twor_sym._fast_twor'] = None\n"
        "warnings.simplefilter('always')\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    from twor_sym import TwoR\n"
        "    a, b = TwoR(), TwoR(l1=2.0)\n"
        "    tau = a.inverse_dynamics([0.1, 0.2], [0.3, 0.4], [0.5, 0.6])\n"
        "print(a.compiled, len(caught), caught[0].category.__name__, 'NumPy path' in str(caught[0].message))\n"
        "import json; print(json.dumps(tau.tolist()))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[0] == "False 1 RuntimeWarning True"
    ref = TwoR().inverse_dynamics([0.1, 0.2], [0.3, 0.4], [0.5, 0.6])
    assert_allclose(json.loads(out[1]), ref, rtol=1e-12)


def test_compiled_results_are_fresh_arrays(rng):
    """Every compiled result is a new array owned by the caller: nothing is recycled, so a result the caller
    holds, views, retypes or resizes never changes under them and never changes the next result."""
    arm = TwoR()
    qs = rng.uniform(-2, 2, (50, 2))
    held = [arm.fk(q) for q in qs]
    views = [arm.mass_matrix(q)[0] for q in qs]
    for _ in range(10):
        arm.fk(qs[1])
    for q, p, v in zip(qs, held, views):
        assert_allclose(p, gen.fk(q, arm.params), rtol=1e-12)
        assert_allclose(v, gen.mass_matrix(q, arm.params)[0], rtol=1e-12)
    q = qs[2]
    fresh = arm.fk(q)
    assert sys.getrefcount(fresh) == 2  # the variable and the call's argument: no hidden owner
    assert fresh.flags.owndata and fresh.flags.writeable and fresh.base is None
    fresh.resize(4, refcheck=True)  # what a fresh array allows
    assert fresh.shape == (4,)
    retyped = arm.fk(q)
    retyped.dtype = np.int64  # reinterpreting a result in place, then dropping it
    del retyped
    assert_allclose(arm.fk(q), gen.fk(q, arm.params), rtol=1e-12)
    a = arm.fk(q)
    a[0] = 123.0
    b = arm.fk(q)
    assert b[0] != 123.0 and a is not b


class _NoFallback:
    """A model's NumPy module whose every function fails the test when called (the compiled path declined)."""

    def __getattr__(self, name):
        def refuse(*args, **kwargs):
            raise AssertionError(f"the compiled path declined and {name} fell back to NumPy")

        return refuse


def test_valid_inputs_are_computed_compiled_without_a_numpy_fallback(monkeypatch):
    """A declining kernel is hidden by the fallback's equal answer; this test sees it. Inputs the validated path
    must convert first (lists, integers, broadcast shapes) are still computed by the extension."""
    from twor_sym import models

    arm, puma = TwoR(), models.puma560()
    for model in (arm.model, puma.model):
        assert model.compiled
        monkeypatch.setattr(model, "numpy", _NoFallback())
    p = np.array([[1.0, 0.5], [0.3, 1.2], [2.0, 0.0]])
    assert arm.reachable(p).all() and arm.reachable([0.5, 0.5])
    q = arm.ik(p, "down")
    assert arm.ik([1, 1], "up").shape == (2,)
    q_mask, ok = arm.ik_with_mask(p, "up")
    assert ok.all() and np.isfinite(q_mask).all()
    # a batch with unreachable targets: the reachable ones are still solved by the extension, the others NaN
    beyond = np.array([[[1.0, 0.5], [3.0, 0.0]], [[0.0, -2.5], [0.3, 1.2]]])
    q_mask, ok = arm.ik_with_mask(beyond, "down")
    assert ok.tolist() == [[True, False], [False, True]]
    assert np.isnan(q_mask[~ok]).all()
    assert_allclose(q_mask[ok], arm.ik(beyond[ok], "down"), rtol=0, atol=0)
    for call in (
        lambda: arm.fk(q),
        lambda: arm.fk([[0, 1], [1, 0]]),  # integers in a list
        lambda: arm.inverse_dynamics(q, [0.1, 0.2], np.zeros((1, 2))),  # shapes that broadcast
        lambda: arm.forward_dynamics(q[0], q, q),
        lambda: arm.mass_matrix(q.tolist()),
        lambda: arm.inverse_dynamics((0.3, 1), [0.1, 0.2], np.array([0.5, 0.1])),  # one sample, mixed kinds
        lambda: arm.ik((0.5, 1), "up"),
        lambda: puma.inverse_dynamics_partials(np.zeros(6), [0.1] * 6, tuple(range(6))),
        lambda: puma.inverse_dynamics(np.zeros((4, 6)), np.ones(6), np.zeros((1, 6))),
        lambda: puma.mass_matrix([0, 0.1, 0.2, 0.3, 0.4, 0.5]),
        lambda: arm.simulate([0.3, 0.2], None, 0.1, dt=0.05).q,  # the integrators' inner loop
        lambda: puma.simulate(np.zeros(6), None, 0.05, dt=0.05, method="rk4").q,
    ):
        assert np.isfinite(call()).all()


def test_the_compiler_is_cc_from_the_environment_then_pythons_own(monkeypatch):
    """``$CC`` (split as a shell would) wins; without it, the compiler Python was built with; a missing one: None."""
    import shlex
    import shutil
    import sysconfig

    from twor_sym._compile import compiler

    monkeypatch.setenv("CC", "true --some-flag 'two words'")
    assert compiler() == ["true", "--some-flag", "two words"]
    monkeypatch.setenv("CC", "no-such-compiler-here")
    assert compiler() is None
    monkeypatch.delenv("CC")
    own = shlex.split(sysconfig.get_config_var("CC") or "cc")
    assert compiler() == (own if shutil.which(own[0]) else None)


def test_a_bound_kernel_takes_only_checked_params():
    """A bound kernel reads its params without checking them on each call, so bind checks them once: a writeable
    array (which could later hold a NaN), a wrong length (read past its end) or dtype is refused."""
    arm = TwoR()
    fallback = arm.model.numpy.fk
    good = arm.params
    assert not good.flags.writeable
    with pytest.raises(ValueError, match="WRITEABLE"):  # and no caller can make the arm's own writeable again
        good.setflags(write=True)
    for other in (models.puma560().params, models.threer().params):
        with pytest.raises(ValueError, match="WRITEABLE"):
            other.setflags(write=True)
    fast.bind("fk", good, fallback)
    writeable = good.copy()
    bad_values = good.copy()
    bad_values[0] = np.nan
    bad_values.setflags(write=False)
    for params, problem in (
        (writeable, "read-only"),
        (bad_values, "finite"),
        (good.astype(np.float32), "float64"),
        (good.tolist(), "float64"),
        (np.float64(1.0), "float64"),
    ):
        with pytest.raises(ValueError, match=problem):
            fast.bind("fk", params, fallback)
    short = good[:-1].copy()
    short.setflags(write=False)
    with pytest.raises(ValueError, match=f"fk takes {good.size} params, not {good.size - 1}"):
        fast.bind("fk", short, fallback)
