"""``make bench`` (third part): identification on the 2-R and the PUMA 560.

* The regressor, one state: twor-sym's compiled ``regressor`` against Pinocchio's
  ``computeJointTorqueRegressor`` on the exported URDF; medians over repeats, ratios within this run.
* The exciting trajectory: ``optimise_excitation`` (CasADi reverse-mode gradients) against the same SLSQP
  problem with SciPy's finite-difference gradients (the generic optimiser a user would reach for), same start,
  same iteration cap: the condition numbers reached and the seconds taken. The peer runs on the 2-R only (on the
  PUMA 560 each of its iterations costs 67 evaluations of the observation matrix).
* The synthetic benchmark (``twor_sym.identify.synthetic_benchmark``): base parameters, recovery errors,
  validation error, the consistent estimate and the energy of a move.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from benchmarks.timing import time_call


def _regressor_single(arm: Any, quick: bool) -> dict[str, Any]:
    import pinocchio as pin

    from twor_sym.verify import pinocchio_model

    model = pinocchio_model(arm)
    data = model.createData()
    rng = np.random.default_rng(3)
    q, dq, ddq = rng.uniform(-1, 1, (3, arm.n))
    repeats = 5 if quick else 15
    return {
        "twor-sym": time_call(lambda: arm.regressor(q, dq, ddq), repeats),
        "Pinocchio computeJointTorqueRegressor": time_call(
            lambda: pin.computeJointTorqueRegressor(model, data, q, dq, ddq), repeats
        ),
    }


def _finite_difference_peer(arm: Any) -> dict[str, Any]:
    """The excitation problem of ``optimise_excitation`` solved by SLSQP with finite-difference gradients."""
    from unittest import mock

    import scipy.optimize

    from twor_sym.identify import excitation

    real = scipy.optimize.minimize

    def without_gradient(fun: Any, x0: Any, jac: Any = None, **kw: Any) -> Any:
        return real(lambda v: fun(v)[0], x0, jac=None, **kw)

    start = time.perf_counter()
    with mock.patch.object(scipy.optimize, "minimize", without_gradient):
        result = excitation.optimise_excitation(arm, seed=0)
    return {"condition": result.condition, "seconds": time.perf_counter() - start, "iterations": result.iterations}


def run(quick: bool = False) -> dict[str, Any]:
    """Every figure of this part."""
    from twor_sym import models
    from twor_sym.identify import optimise_excitation, synthetic_benchmark

    out: dict[str, Any] = {}
    for name in ("twor", "puma560"):
        arm = models.by_name(name)
        ours = optimise_excitation(arm, seed=0)
        entry: dict[str, Any] = {
            "base_parameters": len(arm.base_parameter_names),
            "standard_parameters": len(arm.inertial_parameter_names),
            "regressor_single_s": _regressor_single(arm, quick),
            "excitation": {
                "initial_condition": ours.initial_condition,
                "condition": ours.condition,
                "seconds": ours.seconds,
                "iterations": ours.iterations,
            },
        }
        if name == "twor":
            entry["excitation_peer"] = _finite_difference_peer(arm)
        entry["synthetic"] = synthetic_benchmark(arm).to_json()
        out[name] = entry
    return out
