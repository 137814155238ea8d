"""``make bench`` (second part): the derivation of every shipped model, and the PUMA 560 against its peers.

* Derivation: seconds to derive and render each shipped model (all backends and LaTeX), and the operation
  counts of every generated function, counted two ways: SymPy's ``count_ops`` and multiplications + additions
  (``derive.program.arithmetic_count``, the convention of the published figures).
* PUMA 560, one state: twor-sym against Pinocchio (``rnea``, ``aba``, ``crba`` on the exported URDF) and the
  Robotics Toolbox's ``rne`` where it installs; medians over repeats, ratios within this run.
* PUMA 560, a batch of 10^6 states: twor-sym's inverse dynamics against the memory-traffic floor, measured in the
  same run as NumPy copying the same inputs and output once each, and the Robotics Toolbox where it installs.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from benchmarks.timing import time_call  # noqa: E402

# Published operation counts of 6-joint inverse dynamics (multiplications, additions), from the Robotics
# Toolbox manual's table, for comparison with the PUMA 560 figures.
PUBLISHED = [
    ("general recursive Newton-Euler (6 joints)", 852, 738),
    ("Kane (6 joints)", 646, 394),
    ("ARM package, simplified Newton-Euler, PUMA", 224, 174),
]


def derivation() -> dict[str, Any]:
    """Derivation and rendering time of every shipped model, and the operation counts of its functions."""
    from derive.codegen import render_model
    from derive.functions import function_specs
    from derive.newton_euler import recursion
    from derive.program import arithmetic_count, operation_count, prune
    from derive.regressor import base_inverse_dynamics
    from derive.shipped import shipped_models

    out: dict[str, Any] = {}
    total = 0.0
    for arm in shipped_models():
        start = time.perf_counter()
        render_model(arm)
        seconds = time.perf_counter() - start
        total += seconds
        counts = {}
        for spec in function_specs(arm):
            if spec.program:
                kept = prune(spec.program, spec.exprs)
                counts[spec.name] = (operation_count(kept, spec.exprs), *arithmetic_count(kept, spec.exprs))
        if arm.method == "newton_euler":
            # not a generated function: the inverse dynamics with the base parameters as inputs, as counted
            _, torques = base_inverse_dynamics(arm)
            kept = prune(recursion(arm).program.assignments, torques)
            key = "inverse_dynamics (base parameters as inputs)"
            counts[key] = (operation_count(kept, torques), *arithmetic_count(kept, torques))
        out[arm.name] = {"seconds": seconds, "method": arm.method, "counts": counts}
    out["total_seconds"] = total
    return out


def puma(quick: bool = False) -> dict[str, Any]:
    """The PUMA 560: single calls against Pinocchio (and the Robotics Toolbox), and a 10^6 batch."""
    import pinocchio as pin

    from twor_sym import models
    from twor_sym.verify import pinocchio_model

    arm = models.puma560()
    if not arm.compiled:
        raise SystemExit("the compiled extension of puma560 is not built; the benchmark measures the compiled path")
    model = pinocchio_model(arm)
    data = model.createData()
    rng = np.random.default_rng(3)
    q, dq, x = rng.uniform(-1, 1, (3, 6))
    tau = arm.inverse_dynamics(q, dq, x)
    np.testing.assert_allclose(pin.rnea(model, data, q, dq, x), tau, rtol=1e-10, atol=1e-10)
    d_q, d_dq, _ = (np.array(m) for m in pin.computeRNEADerivatives(model, data, q, dq, x))
    ours = arm.inverse_dynamics_partials(q, dq, x)
    np.testing.assert_allclose(ours[0], d_q, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(ours[1], d_dq, rtol=1e-10, atol=1e-9)
    repeats = 5 if quick else 15
    single = {
        "inverse_dynamics": {
            "twor-sym": time_call(lambda: arm.inverse_dynamics(q, dq, x), repeats),
            "Pinocchio rnea": time_call(lambda: pin.rnea(model, data, q, dq, x), repeats),
        },
        "forward_dynamics": {
            "twor-sym": time_call(lambda: arm.forward_dynamics(q, dq, tau), repeats),
            "Pinocchio aba": time_call(lambda: pin.aba(model, data, q, dq, tau), repeats),
        },
        "mass_matrix": {
            "twor-sym": time_call(lambda: arm.mass_matrix(q), repeats),
            "Pinocchio crba": time_call(lambda: pin.crba(model, data, q), repeats),
        },
        **_derivative_calls(arm, model, data, (q, dq, x, tau), repeats),
    }
    n = 100_000 if quick else 1_000_000
    qs, dqs, xs = (np.ascontiguousarray(a) for a in rng.uniform(-1, 1, (3, n, 6)))
    out = arm.inverse_dynamics(qs, dqs, xs)
    copies = [np.empty_like(a) for a in (qs, dqs, xs, out)]

    def floor() -> None:
        for src, dst in zip((qs, dqs, xs, out), copies):
            np.copyto(dst, src)

    batch = {
        "twor-sym": time_call(lambda: arm.inverse_dynamics(qs, dqs, xs), 5 if quick else 9, 0.0),
        "NumPy copy of inputs and output (floor)": time_call(floor, 5 if quick else 9, 0.0),
    }
    try:
        import roboticstoolbox as rtb

        robot = rtb.models.DH.Puma560()
        robot_plain = robot.nofriction(coulomb=True, viscous=True)
        for link in robot_plain.links:
            link.Jm = 0.0
        single["inverse_dynamics"]["Robotics Toolbox rne"] = time_call(lambda: robot_plain.rne(q, dq, x), repeats)
        m = min(n, 10_000)
        batch_rtb = time_call(lambda: robot_plain.rne(qs[:m], dqs[:m], xs[:m]), 3, 0.0)
        batch["Robotics Toolbox rne"] = {k: (v * n / m if k != "repeats" else v) for k, v in batch_rtb.items()}
    except Exception as exc:  # noqa: BLE001 - optional peer: any failure to import or build means "absent"
        print(f"Robotics Toolbox not available for the PUMA 560: {type(exc).__name__}: {exc}", file=sys.stderr)
    return {"single_call_s": single, "batch": {"n": n, "seconds": batch}}


def derivatives(name: str, quick: bool = False) -> dict[str, Any]:
    """The generated partial derivatives of one shipped arm against Pinocchio's, one state, compiled path."""
    import pinocchio as pin

    from twor_sym import models
    from twor_sym.verify import pinocchio_model

    arm = models.by_name(name)
    if not arm.compiled:
        raise SystemExit(f"the compiled extension of {name} is not built; the benchmark measures the compiled path")
    model = pinocchio_model(arm)
    data = model.createData()
    rng = np.random.default_rng(4)
    q, dq, x = rng.uniform(-1, 1, (3, arm.n))
    tau = arm.inverse_dynamics(q, dq, x)
    theirs = [np.array(m) for m in pin.computeABADerivatives(model, data, q, dq, tau)]
    for ours, ref in zip(arm.forward_dynamics_derivatives(q, dq, tau), theirs[:2]):
        np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
    return {"single_call_s": _derivative_calls(arm, model, data, (q, dq, x, tau), 5 if quick else 15)}


def _derivative_calls(arm: Any, model: Any, data: Any, state: tuple[Any, ...], repeats: int) -> dict[str, Any]:
    """One call of the generated partials (and of the tuples of three matrices) against Pinocchio's."""
    import pinocchio as pin

    q, dq, x, tau = state
    return {
        "inverse_dynamics_partials": {
            "twor-sym": time_call(lambda: arm.inverse_dynamics_partials(q, dq, x), repeats),
            "twor-sym, (d/dq, d/d dq, M) as a tuple": time_call(
                lambda: arm.inverse_dynamics_derivatives(q, dq, x), repeats
            ),
            "Pinocchio computeRNEADerivatives": time_call(
                lambda: pin.computeRNEADerivatives(model, data, q, dq, x), repeats
            ),
        },
        "forward_dynamics_partials": {
            "twor-sym": time_call(lambda: arm.forward_dynamics_partials(q, dq, tau), repeats),
            "twor-sym, (d/dq, d/d dq, M^-1) as a tuple": time_call(
                lambda: arm.forward_dynamics_derivatives(q, dq, tau), repeats
            ),
            "Pinocchio computeABADerivatives": time_call(
                lambda: pin.computeABADerivatives(model, data, q, dq, tau), repeats
            ),
        },
    }


def run(quick: bool = False) -> dict[str, Any]:
    """Every figure of this part."""
    return {"derivation": derivation(), "puma560": puma(quick), "panda": derivatives("panda", quick)}
