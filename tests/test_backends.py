"""The three generated backends (NumPy, CasADi, compiled C) agree with each other."""

import ctypes
import shutil
import subprocess

import numpy as np
import pytest
from conftest import random_parameters
from numpy.testing import assert_allclose
from twor_sym._generated import twor_numpy as gen

from twor_sym import TwoR, backends, casadi_function

INPUT_SIZES = {"q": 2, "dq": 2, "ddq": 2, "tau": 2, "p": 2, "params": len(gen.PARAM_NAMES)}


def _inputs(rng, name, count):
    fn = getattr(gen, name)
    names = fn.__code__.co_varnames[: fn.__code__.co_argcount]
    out = {}
    for arg in names:
        if arg == "params":
            out[arg] = np.array([[random_parameters(rng)[k] for k in gen.PARAM_NAMES] for _ in range(count)])
        elif arg == "p":
            out[arg] = rng.uniform(-1.5, 1.5, (count, 2))
        else:
            out[arg] = rng.uniform(-3, 3, (count, INPUT_SIZES[arg]))
    return out


@pytest.fixture(scope="module")
def clib(tmp_path_factory):
    """The generated C compiled into a shared library (as CasADi's check_codegen does)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc, "a C compiler is required to test the generated C"
    sources, header = backends.c_sources()
    assert sources, "the 2-R's generated C is missing"
    out = tmp_path_factory.mktemp("clib") / "libtwor.so"
    subprocess.run(
        [
            cc,
            "-O2",
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-Wno-unused-parameter",
            "-shared",
            "-fPIC",
            "-I",
            str(header.parent),
            *map(str, sources),
            "-o",
            str(out),
            "-lm",
        ],
        check=True,
    )
    return ctypes.CDLL(str(out))


@pytest.mark.parametrize("name", gen.FUNCTIONS)
def test_numpy_casadi_and_c_agree(name, rng, clib):
    count = 64
    inputs = _inputs(rng, name, count)
    ref = getattr(gen, name)(**inputs)
    shape = gen.OUTPUT_SHAPES[name]
    size = int(np.prod(shape)) if shape else 1
    # CasADi: evaluated sample by sample, numeric DM results
    f = casadi_function(name)
    assert f.name_in() == list(inputs)
    cas = np.stack([np.asarray(f(*[inputs[k][i] for k in inputs])).reshape(shape) for i in range(count)])
    # C: the batch entry point, packed outputs
    out = np.zeros((count, size))
    ptr = ctypes.POINTER(ctypes.c_double)
    args = [ctypes.c_size_t(count)]
    for k in inputs:
        arr = np.ascontiguousarray(inputs[k])
        args += [arr.ctypes.data_as(ptr), ctypes.c_size_t(arr.shape[-1])]
    args.append(out.ctypes.data_as(ptr))
    getattr(clib, f"twor_{name}_batch")(*args)
    c_out = out.reshape((count, *shape))
    scale = max(np.abs(ref).max(), 1.0)
    assert_allclose(cas, ref, rtol=1e-12, atol=1e-12 * scale)
    assert_allclose(c_out, ref, rtol=1e-12, atol=1e-12 * scale)


def test_numpy_functions_broadcast_over_batch_shapes(rng):
    arm = TwoR()
    q = rng.uniform(-3, 3, (4, 5, 2))
    dq = rng.uniform(-3, 3, (5, 2))
    tau = arm.inverse_dynamics(q, dq, np.zeros(2))
    assert tau.shape == (4, 5, 2)
    assert_allclose(tau[2, 3], arm.inverse_dynamics(q[2, 3], dq[3], [0.0, 0.0]), rtol=1e-15)
    assert arm.mass_matrix(q).shape == (4, 5, 2, 2)
    assert arm.kinetic_energy(q, dq).shape == (4, 5)
    assert np.ndim(arm.potential_energy([0.1, 0.2])) == 0


def test_casadi_functions_differentiate(rng):
    """The CasADi Function is symbolic: its Jacobian of the kinetic energy in dq is M dq."""
    import casadi as ca

    f = casadi_function("kinetic_energy")
    q, dq, params = ca.SX.sym("q", 2), ca.SX.sym("dq", 2), ca.SX.sym("params", 9)
    grad = ca.Function("g", [q, dq, params], [ca.jacobian(f(q, dq, params), dq)])
    arm = TwoR(**random_parameters(rng))
    qv, dqv = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
    assert_allclose(np.asarray(grad(qv, dqv, arm.params)).ravel(), arm.mass_matrix(qv) @ dqv, rtol=1e-12)


@pytest.mark.parametrize("model", ["threer", "puma560", "stanford", "panda"])
def test_generated_c_of_every_model_compiles_without_warnings(tmp_path, model):
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc, "a C compiler is required to test the generated C"
    sources, header = backends.c_sources(model)
    assert len(sources) >= 2, "the one-sample functions and the batch kernels come in files of their own"
    flags = ["-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter", "-shared", "-fPIC"]
    subprocess.run(
        [cc, *flags, "-I", str(header.parent), *map(str, sources), "-o", str(tmp_path / "lib.so"), "-lm"], check=True
    )
