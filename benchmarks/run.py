"""``make bench``: time twor-sym's paths against their peers in one run, on this machine.

Peers: Pinocchio (the exported URDF), SymPy ``lambdify`` with the ``math`` module (of the same derivation),
a CasADi Function called with NumPy arguments, the generated NumPy closed form, and the Robotics Toolbox for
Python when it is installed. Every path is first checked to give the same numbers as twor-sym's NumPy path.

Single calls use one state (arrays of shape (2,)); batches use N states (N, 2), N = 1 ... 10^7. Each figure is
the median over repeats, with the interquartile range as its spread; ratios are medians over medians from the
same run. Writes ``bench-out/bench.json`` and ``bench-out/bench.md``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from benchmarks.timing import machine, time_call  # noqa: E402


def build_paths(arm: Any) -> dict[str, dict[str, Callable[..., Any]]]:
    """For each operation, the callables of every path, each taking (q, dq, x) with x = ddq, tau or a target."""
    import pinocchio as pin
    import sympy as sp
    from twor_sym._generated import twor_numpy as gen

    from derive import dynamics, ik, kinematics
    from derive.model import planar_2r
    from twor_sym import casadi_function
    from twor_sym.verify import pinocchio_model

    model = planar_2r()
    params = arm.params
    values = dict(zip(model.params, params.tolist()))
    model_pin = pinocchio_model(arm)
    data = model_pin.createData()
    tool = model_pin.getFrameId("tool0")
    x, y = ik.ik_target_symbols()

    def lamb(expr: Any, args: list[Any]) -> Callable[..., Any]:
        return sp.lambdify(
            args,
            sp.sympify(expr).subs(values) if not isinstance(expr, list) else [sp.sympify(e).subs(values) for e in expr],
            "math",
        )

    q_sym, dq_sym, ddq_sym, tau_sym = list(model.q), list(model.dq), list(model.ddq), list(model.tau)
    l_id = lamb(list(dynamics.euler_lagrange_torques(model)), q_sym + dq_sym + ddq_sym)
    l_fd = lamb(list(dynamics.forward_dynamics(model)), q_sym + dq_sym + tau_sym)
    l_m = lamb(list(dynamics.mass_matrix(model)), q_sym)
    l_fk = lamb([kinematics.end_effector_position(model)[i] for i in (0, 1)], q_sym)
    l_ik = lamb(list(ik.inverse_kinematics_2r(model, "up")), [x, y])

    c = {n: casadi_function(n) for n in ("inverse_dynamics", "forward_dynamics", "mass_matrix", "fk", "ik_elbow_up")}

    def pin_fk(q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(model_pin, data, q)
        return data.oMf[tool].translation[:2].copy()

    paths: dict[str, dict[str, Callable[..., Any]]] = {}
    for op, engine, pin_call, lam, closed in (
        ("inverse_dynamics", "Pinocchio rnea", pin.rnea, l_id, gen.inverse_dynamics),
        ("forward_dynamics", "Pinocchio aba", pin.aba, l_fd, gen.forward_dynamics),
    ):
        paths[op] = {
            "twor-sym": getattr(arm, op),
            engine: lambda q, dq, x, f=pin_call: f(model_pin, data, q, dq, x),
            "SymPy lambdify (math)": lambda q, dq, x, f=lam: f(q[0], q[1], dq[0], dq[1], x[0], x[1]),
            "CasADi Function": lambda q, dq, x, f=c[op]: f(q, dq, x, params),
            "NumPy closed form": lambda q, dq, x, f=closed: f(q, dq, x, params),
        }
    paths |= {
        "mass_matrix": {
            "twor-sym": lambda q, dq, _: arm.mass_matrix(q),
            "Pinocchio crba": lambda q, dq, _: pin.crba(model_pin, data, q),
            "SymPy lambdify (math)": lambda q, dq, _: l_m(q[0], q[1]),
            "CasADi Function": lambda q, dq, _: c["mass_matrix"](q, params),
            "NumPy closed form": lambda q, dq, _: gen.mass_matrix(q, params),
        },
        "fk": {
            "twor-sym": lambda q, dq, _: arm.fk(q),
            "Pinocchio framesForwardKinematics": lambda q, dq, _: pin_fk(q),
            "SymPy lambdify (math)": lambda q, dq, _: l_fk(q[0], q[1]),
            "CasADi Function": lambda q, dq, _: c["fk"](q, params),
            "NumPy closed form": lambda q, dq, _: gen.fk(q, params),
        },
        "ik": {
            "twor-sym": lambda q, dq, p: arm.ik(p, "up"),
            "SymPy lambdify (math)": lambda q, dq, p: l_ik(p[0], p[1]),
            "CasADi Function": lambda q, dq, p: c["ik_elbow_up"](p, params),
            "NumPy closed form": lambda q, dq, p: gen.ik_elbow_up(p, params),
        },
    }
    try:
        import roboticstoolbox as rtb

        robot = rtb.DHRobot(
            [
                rtb.RevoluteDH(a=arm.l1, m=arm.m1, r=[arm.lc1 - arm.l1, 0, 0], I=[0, 0, arm.I1, 0, 0, 0]),
                rtb.RevoluteDH(a=arm.l2, m=arm.m2, r=[arm.lc2 - arm.l2, 0, 0], I=[0, 0, arm.I2, 0, 0, 0]),
            ],
            gravity=[0, -arm.g, 0],  # the gravitational acceleration vector
        )
        paths["inverse_dynamics"]["Robotics Toolbox rne"] = lambda q, dq, a: robot.rne(q, dq, a)
    except Exception as exc:  # noqa: BLE001 - optional peer: any failure to import or build means "absent"
        print(f"Robotics Toolbox not available: {type(exc).__name__}: {exc}", file=sys.stderr)
    return paths


def check_paths(paths: dict[str, dict[str, Callable[..., Any]]], state: tuple[np.ndarray, ...]) -> None:
    """Every path gives twor-sym's numbers (to 1e-9 relative) before anything is timed."""
    q, dq, x, target = state
    for op, by_path in paths.items():
        third = target if op == "ik" else x
        ref = np.asarray(by_path["NumPy closed form"](q, dq, third), dtype=float).ravel()
        for name, fn in by_path.items():
            got = np.asarray(fn(q, dq, third), dtype=float).ravel()
            if got.shape == (4,) and op == "mass_matrix":
                got = np.asarray(got).reshape(2, 2)
                got = (np.triu(got) + np.triu(got, 1).T).ravel()  # crba fills the upper triangle
            err = np.abs(got - ref).max() / max(np.abs(ref).max(), 1e-300)
            if not err <= 1e-9:
                raise SystemExit(f"{op}: {name} differs from the NumPy closed form by {err:.2e} relative: {got} {ref}")


def _batch_calls(op: str, arm: Any, gen: Any, qs: np.ndarray, dqs: np.ndarray, xs: np.ndarray) -> tuple[Any, Any]:
    """twor-sym's default path and the NumPy closed form for a batch of ``op``."""
    params = arm.params
    if op == "inverse_dynamics":
        return (lambda: arm.inverse_dynamics(qs, dqs, xs)), (lambda: gen.inverse_dynamics(qs, dqs, xs, params))
    if op == "forward_dynamics":
        return (lambda: arm.forward_dynamics(qs, dqs, xs)), (lambda: gen.forward_dynamics(qs, dqs, xs, params))
    return (lambda: arm.mass_matrix(qs)), (lambda: gen.mass_matrix(qs, params))


def run(quick: bool = False) -> dict[str, Any]:
    """Time everything; returns the results as a dict (also written to bench-out/)."""
    from twor_sym._generated import twor_numpy as gen

    from twor_sym import TwoR

    arm = TwoR(l1=1.0, l2=0.8, m1=16.92, m2=12.0, lc1=0.48, lc2=0.4, I1=1.37887, I2=0.7, g=9.81)
    if not arm.compiled:
        raise SystemExit("the compiled extension is not built; the benchmark measures the default (compiled) path")
    rng = np.random.default_rng(7)
    q, dq, x = rng.uniform(-2, 2, (3, 2))
    target = arm.fk(rng.uniform(-2, 2, 2))
    paths = build_paths(arm)
    # the same numbers as Python lists, as a user types them: the compiled kernel converts them itself
    lists = (q.tolist(), dq.tolist(), x.tolist())
    for op in ("inverse_dynamics", "forward_dynamics"):
        method = getattr(arm, op)
        paths[op]["twor-sym, Python lists"] = lambda q_, dq_, x_, f=method: f(*lists)
    check_paths(paths, (q, dq, x, target))
    repeats = 5 if quick else 15
    single: dict[str, dict[str, Any]] = {}
    for op, by_path in paths.items():
        third = target if op == "ik" else x
        single[op] = {
            name: time_call(lambda fn=fn, third=third: fn(q, dq, third), repeats) for name, fn in by_path.items()
        }
    sizes = [1, 10, 100, 1000, 10_000, 100_000, 1_000_000] + ([] if quick else [10_000_000])
    batch: dict[str, dict[str, dict[str, Any]]] = {}
    for op in ("inverse_dynamics", "forward_dynamics", "mass_matrix"):
        batch[op] = {}
        for n in sizes if op == "inverse_dynamics" else [1000, 1_000_000]:
            qs, dqs, xs = rng.uniform(-2, 2, (3, n, 2))
            ours, theirs = _batch_calls(op, arm, gen, qs, dqs, xs)
            np.testing.assert_allclose(ours(), theirs(), rtol=1e-10, atol=1e-9)
            reps = 3 if n >= 10_000_000 else (5 if quick else 9)
            target_s = 0.05 if n < 1_000_000 else 0.0
            entry = {}
            for name, fn in (("twor-sym", ours), ("NumPy closed form", theirs)):
                st = time_call(fn, reps, target_s)
                entry[name] = {k: (v / n if k in ("median", "p25", "p75") else v) for k, v in st.items()}
            batch[op][str(n)] = entry
    return {"machine": machine(), "single_call_s": single, "batch_s_per_sample": batch}


def markdown(results: dict[str, Any]) -> str:
    """The results as Markdown tables (``benchmarks/templates/bench.md.jinja``)."""
    import jinja2

    from benchmarks.serial_arms import PUBLISHED

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(Path(__file__).parent / "templates")),
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
    )
    return env.get_template("bench.md.jinja").render(
        results={"serial_arms": None, "identification": None, "planning": None, "single_call_s": None, **results},
        published=PUBLISHED,
    )


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``make bench``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "bench-out")
    parser.add_argument("--quick", action="store_true", help="fewer repeats, no 10^7 batch")
    parts = ("twor", "serial-arms", "identification", "planning", "urdf", "ik")
    parser.add_argument(
        "--part",
        action="append",
        choices=parts,
        help="run only this part (repeat for several; default: all): the 2-R's calls and batches, the serial "
        "arms, identification, planning, the URDF arms, the closed-form inverse kinematics",
    )
    args = parser.parse_args(argv)
    chosen = args.part or list(parts)
    from benchmarks import identification, ik, planning, serial_arms, urdf
    from twor_sym._io import write_atomic

    results: dict[str, Any] = run(args.quick) if "twor" in chosen else {"machine": machine()}
    results["serial_arms"] = serial_arms.run(args.quick) if "serial-arms" in chosen else None
    results["identification"] = identification.run(args.quick) if "identification" in chosen else None
    results["planning"] = planning.run(args.quick) if "planning" in chosen else None
    results["urdf"] = urdf.run(args.quick) if "urdf" in chosen else None
    results["ik"] = ik.run(args.quick) if "ik" in chosen else None
    write_atomic(args.out / "bench.json", (json.dumps(results, indent=2) + "\n").encode())
    table = markdown(results) + ("\n" + urdf.markdown(results["urdf"]) if results["urdf"] else "")
    table += ik.markdown(results["ik"]) if results["ik"] else ""
    write_atomic(args.out / "bench.md", table.encode())
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
