"""``make bench`` (URDF part): real arms from their URDF, and description files with generic numbers.

* For each URDF of ``example-robot-data`` that the tests check (UR3, UR5, UR10, Panda with its fingers locked,
  xArm7, Kinova Jaco 2): seconds to read and derive it (all backends and LaTeX), seconds to compile its C
  (``--optimise quick``, every core, no object cache), and for the UR5 and the Panda one call of inverse dynamics,
  mass matrix and forward dynamics against Pinocchio's ``rnea``, ``crba`` and ``aba`` on the same file, same run.
* Random description files of 4 to 7 joints (modified D-H) whose angles are generic floats (no multiple of pi/2),
  and the same with a symbolic twist shared by every joint after the first, and with two symbolic twists and a
  symbolic length shared by two joints: seconds to derive each (the base parameters were the wall: an exact row
  reduction that had not finished in 300 s for 4 joints, nor in 30 minutes for a twist shared by two).
* For the UR5 and the Panda: the operation counts (multiplications, additions) of the inverse dynamics, mass
  matrix and forward dynamics derived from the URDF and from the description file ``twor-sym dh`` writes for it.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

from urdf_samples import ROBOTS, pinocchio_model, robots_directory  # noqa: E402

from benchmarks.timing import time_call  # noqa: E402

CALLS = ("ur5", "panda")


def _random_description(seed: int, joints: int, symbols: str = "") -> str:
    """A modified-D-H description file with generic float angles and lengths (no multiple of pi/2).

    ``symbols``: "" (numbers only), "shared" (the twists of joints 2..n one symbol, al), "mixed" (twists al and be
    alternating, and a length l shared by joints 3 and 5).
    """
    rng = np.random.default_rng(seed)

    def r(lo: float, hi: float) -> float:
        return float(rng.uniform(lo, hi))

    rows = []
    for _ in range(joints):
        xx, yy = r(0.01, 0.1), r(0.01, 0.1)
        zz = r(abs(xx - yy) + 1e-3, xx + yy)
        alpha: str = repr(r(0.2, 1.4) * (1 if rng.random() < 0.5 else -1))
        a: str = repr(r(0.05, 0.5))
        if symbols and len(rows) > 0:
            twin = symbols == "mixed" and len(rows) % 2 == 0
            alpha = '{ symbol = "be", deg = 70 }' if twin else '{ symbol = "al", deg = 80 }'
        if symbols == "mixed" and len(rows) in (2, 4):
            a = '{ symbol = "l", value = 0.3 }'
        rows.append(
            f"[[joint]]\na = {a}\nalpha = {alpha}\nd = {r(0.05, 0.5)!r}\ntheta = {r(-1, 1)!r}\n"
            f"mass = {r(0.5, 5)!r}\ncom = [{r(-0.1, 0.1)!r}, 0.01, 0.02]\n"
            f"inertia = {{ xx = {xx!r}, yy = {yy!r}, zz = {zz!r} }}\n"
        )
    return f'name = "generic{joints}{symbols}"\nconvention = "modified"\n' + "\n".join(rows)


def run(quick: bool = False) -> dict[str, Any]:
    """Derive, compile and call the URDF arms; derive the generic description files."""
    from derive.codegen import render_model
    from derive.description import parse_description
    from derive.urdf import load_urdf
    from twor_sym.models import load

    robots = robots_directory()
    if robots is None:
        raise SystemExit("the URDF benchmark needs example-robot-data: pip install example-robot-data")
    out: dict[str, Any] = {"robots": {}, "generic": {}}
    rng = np.random.default_rng(3)
    with tempfile.TemporaryDirectory() as tmp:
        import os

        os.environ["TWOR_SYM_CACHE"] = ""  # every compile from scratch
        for name, (file, tip, locks) in ROBOTS.items():
            if quick and name not in CALLS:
                continue
            start = time.perf_counter()
            read = load_urdf(robots / file, tip=tip, locks=locks)
            directory = Path(tmp) / name
            path, log, derive_s, compile_s = _derive_and_compile(read.model, directory, start)
            entry: dict[str, Any] = {"joints": read.model.n, "derive_s": derive_s, "compile_s": compile_s}
            if path is None:
                entry["compile_error"] = log[:500]
            if name in CALLS and path is not None:
                arm = load(directory)
                model = pinocchio_model(robots / file, locks)
                entry["calls"] = _calls(arm, model, rng, 5 if quick else 15)
                peer = _locked_urdf(robots / file, locks, Path(tmp) / f"{name}_locked.urdf")
                entry["adam"] = _adam(arm, peer, read.joints, rng, 5 if quick else 15)
            out["robots"][name] = entry
        for symbols in ("", "shared", "mixed"):
            for joints in (4, 5, 6, 7) if not quick else (4,):
                start = time.perf_counter()
                text = _random_description(joints, joints, symbols)
                arm = parse_description(_tomllib().loads(text), f"generic{joints}{symbols}")
                key = f"{joints} joints, {symbols or 'numbers'}"
                if joints == 7:  # the 7-joint arm: derived, written and compiled
                    path, log, derive_s, compile_s = _derive_and_compile(arm, Path(tmp) / arm.name, start)
                    out["generic"][key] = {"derive_s": derive_s, "compile_s": compile_s, "compiled": path is not None}
                else:
                    render_model(arm)
                    out["generic"][key] = {"derive_s": time.perf_counter() - start}
        out["counts"] = _operation_counts(robots)
    return out


def _derive_and_compile(model: Any, directory: Path, start: float) -> tuple[Path | None, str, float, float]:
    """Derive ``model`` into ``directory`` and compile it there: (extension or None, log, derive s, compile s).

    The derivation's seconds count from ``start`` (reading the file included) to the tree written and formatted.
    """
    from derive.codegen import render_model, write_tree
    from twor_sym._compile import build_extension, extension_path

    files = render_model(model)
    built: dict[str, Any] = {}

    def compile_into(d: Path) -> None:
        built["derive_s"] = time.perf_counter() - start  # read, derive, render, write and format
        begin = time.perf_counter()
        built["path"], built["log"] = build_extension(d, model.name, "quick")
        built["compile_s"] = time.perf_counter() - begin

    write_tree(files, directory, finish=compile_into, built=frozenset({extension_path(directory, model.name).name}))
    return built["path"], built["log"], built["derive_s"], built["compile_s"]


def _operation_counts(robots: Path) -> dict[str, Any]:
    """Multiplications and additions of three functions, derived from the URDF and from its D-H table."""
    from derive import newton_euler, regressor
    from derive.description import parse_description
    from derive.dh_table import description_text, dh_table
    from derive.functions import function_specs
    from derive.program import arithmetic_count, prune
    from derive.urdf import load_urdf

    def counts(arm: Any) -> dict[str, tuple[int, int]]:
        newton_euler.clear_caches()
        regressor.clear_caches()
        found = {}
        for spec in function_specs(arm):
            if spec.name in ("inverse_dynamics", "mass_matrix", "forward_dynamics") and spec.program:
                found[spec.name] = arithmetic_count(prune(spec.program, spec.exprs), spec.exprs)[:2]
        return found

    out: dict[str, Any] = {}
    for name in CALLS:
        file, tip, locks = ROBOTS[name]
        chain = load_urdf(robots / file, tip=tip, locks=locks).model
        table = parse_description(_tomllib().loads(description_text(dh_table(chain), file)), f"{name}.toml")
        out[name] = {"urdf": counts(chain), "dh": counts(table)}
    return out


def _calls(arm: Any, model: Any, rng: np.random.Generator, repeats: int) -> dict[str, Any]:
    """One call of inverse dynamics, mass matrix and forward dynamics against rnea, crba, aba; medians."""
    import pinocchio as pin

    data = model.createData()
    q, dq, ddq = rng.uniform(-1, 1, arm.n), rng.normal(size=arm.n), rng.normal(size=arm.n)
    tau = arm.inverse_dynamics(q, dq, ddq)
    pairs = {
        "inverse dynamics / rnea": (
            lambda: arm.inverse_dynamics(q, dq, ddq),
            lambda: pin.rnea(model, data, q, dq, ddq),
        ),
        "mass matrix / crba": (lambda: arm.mass_matrix(q), lambda: pin.crba(model, data, q)),
        "forward dynamics / aba": (lambda: arm.forward_dynamics(q, dq, tau), lambda: pin.aba(model, data, q, dq, tau)),
    }
    out: dict[str, Any] = {}
    for op, (ours, theirs) in pairs.items():
        a, b = time_call(ours, repeats), time_call(theirs, repeats)
        out[op] = {"twor_sym_s": a["median"], "pinocchio_s": b["median"], "ratio": a["median"] / b["median"]}
    return out


def _locked_urdf(urdf: Path, locks: dict[str, float], out: Path) -> Path:
    """``urdf`` with each locked joint made fixed at its value (its origin moved along or turned about its axis).

    adam takes a list of the joints that move and, for the Panda, fails on its fingers left out of that list ("Matrix
    product with incompatible dimensions"); fixed at the same values as twor-sym locks them, the two arms are one.
    """
    if not locks:
        return urdf
    import xml.etree.ElementTree as ET

    from scipy.spatial.transform import Rotation

    tree = ET.parse(urdf)
    for joint in tree.getroot().iter("joint"):
        if joint.get("name") not in locks:
            continue
        value = locks[joint.get("name")]
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin")
        xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
        rpy = np.array([float(v) for v in origin.get("rpy", "0 0 0").split()])
        axis_element = joint.find("axis")
        axis = np.array([float(v) for v in (axis_element.get("xyz") if axis_element is not None else "1 0 0").split()])
        turn = Rotation.from_euler("xyz", rpy)  # URDF's rpy: Rz(yaw) Ry(pitch) Rx(roll), fixed axes
        if joint.get("type") == "prismatic":
            xyz = xyz + turn.apply(axis * value)
        else:
            rpy = (turn * Rotation.from_rotvec(axis * value)).as_euler("xyz")
        origin.set("xyz", " ".join(repr(float(v)) for v in xyz))
        origin.set("rpy", " ".join(repr(float(v)) for v in rpy))
        joint.set("type", "fixed")
        for tag in ("axis", "limit", "mimic", "dynamics"):
            for child in joint.findall(tag):
                joint.remove(child)
    tree.write(out)
    return out


def _adam(arm: Any, urdf: Path, joints: tuple[str, ...], rng: np.random.Generator, repeats: int) -> dict[str, Any]:
    """One call of twor-sym against the CasADi functions of adam (adam-robotics) on the same URDF.

    ``KinDynComputations(urdf, joints).mass_matrix_fun()`` and ``bias_force_fun()``, called with NumPy arrays and the
    base at the identity, as adam's README shows, against twor-sym's mass matrix and inverse dynamics at zero
    acceleration; ``{"missing": ...}`` when adam is not installed (``make bench`` installs it: the ``bench`` extra).
    """
    try:
        from adam.casadi import KinDynComputations
    except ImportError as exc:
        return {"missing": f"adam-robotics[casadi] is not installed ({exc})"}
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            kd = KinDynComputations(str(urdf), list(joints))
        mass, bias = kd.mass_matrix_fun(), kd.bias_force_fun()
    except Exception as exc:  # noqa: BLE001 - a peer that cannot build this arm is reported, not fatal
        return {"missing": f"adam could not build this URDF: {' '.join(str(exc).split())[:160]}"}
    base, zero = np.eye(4), np.zeros(6)
    q, dq = rng.uniform(-1, 1, arm.n), rng.normal(size=arm.n)
    ddq = np.zeros(arm.n)
    # the same numbers: adam's floating-base quantities restricted to the joints, the base at rest at the identity
    m_adam = np.asarray(mass(base, q))[6:, 6:]
    h_adam = np.asarray(bias(base, q, zero, dq)).ravel()[6:]
    # M agrees to rounding; the bias forces differ by adam's standard gravity (9.80665 against the model's 9.81 m/s^2)
    out: dict[str, Any] = {
        "mass_matrix_difference": float(np.abs(m_adam - arm.mass_matrix(q)).max()),
        "bias_difference": float(np.abs(h_adam - arm.inverse_dynamics(q, dq, ddq)).max()),
    }
    for op, ours, theirs in (
        ("mass matrix / mass_matrix_fun", lambda: arm.mass_matrix(q), lambda: mass(base, q)),
        (
            "inverse dynamics, ddq = 0 / bias_force_fun",
            lambda: arm.inverse_dynamics(q, dq, ddq),
            lambda: bias(base, q, zero, dq),
        ),
    ):
        a, b = time_call(ours, repeats), time_call(theirs, repeats)
        out[op] = {"twor_sym_s": a["median"], "adam_s": b["median"], "ratio": a["median"] / b["median"]}
    return out


def _tomllib() -> Any:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    return tomllib


def markdown(results: dict[str, Any]) -> str:
    """The URDF part as Markdown."""
    lines = [
        "URDF arms (`benchmarks/urdf.py`): read and derive (all backends and LaTeX), compile (quick, every core, "
        "no cache):",
        "",
        "| arm | joints | derive (s) | compile (s) | derive + compile (s) |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for name, e in results["robots"].items():
        total = e["derive_s"] + e["compile_s"]
        lines.append(f"| {name} | {e['joints']} | {e['derive_s']:.1f} | {e['compile_s']:.1f} | {total:.1f} |")
    lines += ["", "One call, one state, against Pinocchio on the same URDF (medians, same run):", ""]
    lines += ["| arm | operation | twor-sym (µs) | Pinocchio (µs) | ratio |", "| --- | --- | ---: | ---: | ---: |"]
    for name, e in results["robots"].items():
        for op, c in e.get("calls", {}).items():
            lines.append(
                f"| {name} | {op} | {c['twor_sym_s'] * 1e6:.3f} | {c['pinocchio_s'] * 1e6:.3f} | {c['ratio']:.2f} |"
            )
    lines += [
        "",
        "One call against adam's CasADi functions on the same URDF (called as its README shows), same run; the mass "
        "matrices agree to rounding, the bias forces differ by adam's standard gravity (9.80665 against 9.81 m/s^2):",
        "",
    ]
    lines += ["| arm | operation | twor-sym (µs) | adam (µs) | ratio |", "| --- | --- | ---: | ---: | ---: |"]
    for name, e in results["robots"].items():
        adam = e.get("adam", {})
        if "missing" in adam:
            lines.append(f"| {name} | {adam['missing']} | | | |")
        for op, c in adam.items():
            if isinstance(c, dict):
                lines.append(
                    f"| {name} | {op} | {c['twor_sym_s'] * 1e6:.3f} | {c['adam_s'] * 1e6:.3f} | {c['ratio']:.3f} |"
                )
        if "mass_matrix_difference" in adam:
            lines.append(
                f"| {name} | largest difference of the mass matrices: {adam['mass_matrix_difference']:.1e} kg m^2; "
                f"of the bias forces: {adam['bias_difference']:.1e} N m | | | |"
            )
    lines += [
        "",
        "Description files (modified D-H) with generic float angles, with a symbolic twist shared by every joint "
        "after the first, and with two symbolic twists and a shared symbolic length; seconds to derive (read, derive, "
        "render, write and format), and for 7 joints to compile (quick, every core, no cache):",
        "",
    ]
    lines += ["| joints, numbers | derive (s) | compile (s) | derive + compile (s) |", "| --- | ---: | ---: | ---: |"]
    for k, v in results["generic"].items():
        if "compile_s" in v:
            failed = "" if v["compiled"] else " (no extension)"
            both = v["derive_s"] + v["compile_s"]
            lines.append(f"| {k} | {v['derive_s']:.1f} | {v['compile_s']:.1f}{failed} | {both:.1f} |")
        else:
            lines.append(f"| {k} | {v['derive_s']:.1f} | | |")
    lines += ["", "Operations (multiplications / additions) from the URDF and from its `twor-sym dh` table:", ""]
    lines += ["| arm | function | URDF | D-H table |", "| --- | --- | ---: | ---: |"]
    for name, c in results.get("counts", {}).items():
        for function, (mul, add) in c["urdf"].items():
            dmul, dadd = c["dh"][function]
            lines.append(f"| {name} | {function} | {mul} / {add} | {dmul} / {dadd} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    import json

    result = run("--quick" in sys.argv)
    print(json.dumps(result, indent=2))
    print(markdown(result))
