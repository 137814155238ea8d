"""Cross-checks of any ``SerialArm`` against two independent engines, Pinocchio and MuJoCo.

Pinocchio loads the exported URDF and MuJoCo the exported MJCF, as the paper checked its model with SolidWorks and
Simulink.

Every check reports ``error = max |twor-sym - engine| / max |engine|`` over its samples (a relative error on the
scale of the quantity) beside its tolerance. Pinocchio and MuJoCo are optional dependencies
(``pip install "twor-sym[verify]"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from twor_sym.arm import SerialArm
from twor_sym.export import chain, export_mjcf, export_urdf
from twor_sym.integrate import simulate
from twor_sym.motion import PAPER_TRAJECTORIES_DEG, paper_trajectory
from twor_sym.twor import TwoR

STUDY_NAMES = {"section_5_1": "Section 5.1 trajectory", "appendix": "Appendix trajectory"}
PINOCCHIO_TOL = 1e-10
MUJOCO_TOL = 1e-9


@dataclass(frozen=True)
class Check:
    """One comparison: what, against which engine, the error found, the tolerance, and how it was measured."""

    name: str
    engine: str
    error: float
    tolerance: float
    detail: str = ""

    @property
    def passed(self) -> bool:
        """Whether the error is within the tolerance."""
        return bool(self.error <= self.tolerance)


def _relative(ours: Any, ref: Any) -> float:
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    scale = float(np.abs(ref).max())
    return float(np.abs(ours - ref).max() / (scale if scale > 0 else 1.0))


def _import(name: str) -> Any:
    try:
        return __import__(name)
    except ImportError:
        package = {"pinocchio": "pin", "mujoco": "mujoco"}[name]
        raise ImportError(
            f"twor-sym verify needs {name} (pip package '{package}'): pip install 'twor-sym[verify]'"
        ) from None


def random_states(arm: SerialArm, samples: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Seeded random ``(q, dq, ddq, tau)``, each shape (samples, n), SI units; ``q`` within the joint limits."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(*arm.sampling_box, (samples, arm.n))
    dq = rng.uniform(-4.0, 4.0, (samples, arm.n))
    ddq = rng.uniform(-20.0, 20.0, (samples, arm.n))
    tau = arm.inverse_dynamics(q, dq, rng.uniform(-20.0, 20.0, (samples, arm.n)))
    return q, dq, ddq, tau


def pinocchio_model(arm: SerialArm) -> Any:
    """The exported URDF loaded in Pinocchio, with the arm's gravity."""
    pin = _import("pinocchio")
    model = pin.buildModelFromXML(export_urdf(arm))
    model.gravity.linear = np.array(chain(arm)["gravity"], dtype=float)
    return model


def pinocchio_checks(arm: SerialArm, samples: int = 100, seed: int = 0) -> list[Check]:
    """rnea, crba, aba, gravity, Coriolis, the tool pose and the Jacobian of the URDF in Pinocchio."""
    pin = _import("pinocchio")
    model = pinocchio_model(arm)
    data = model.createData()
    tool = model.getFrameId("tool0")
    q, dq, ddq, tau = random_states(arm, samples, seed)
    rows = [0, 1] if arm.model.planar else list(range(6))
    rnea, crba, aba, grav, cdq, csym, pose, jac = [], [], [], [], [], [], [], []
    for i in range(samples):
        rnea.append(pin.rnea(model, data, q[i], dq[i], ddq[i]).copy())
        m = pin.crba(model, data, q[i]).copy()
        crba.append(np.triu(m) + np.triu(m, 1).T)
        aba.append(pin.aba(model, data, q[i], dq[i], tau[i]).copy())
        grav.append(pin.computeGeneralizedGravity(model, data, q[i]).copy())
        c = pin.computeCoriolisMatrix(model, data, q[i], dq[i]).copy()
        cdq.append(c @ dq[i])
        csym.append(c + c.T)  # = dM/dt for Pinocchio's C: ours must have the same symmetric part
        pin.framesForwardKinematics(model, data, q[i])
        pose.append(data.oMf[tool].homogeneous.copy())
        j = pin.computeFrameJacobian(model, data, q[i], tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        jac.append(j[rows, :].copy())
    ours_c = arm.coriolis(q, dq)
    what = f"{samples} random states, seed {seed}"
    return [
        Check(
            "inverse dynamics (rnea)",
            "Pinocchio",
            _relative(arm.inverse_dynamics(q, dq, ddq), rnea),
            PINOCCHIO_TOL,
            what,
        ),
        Check("mass matrix (crba)", "Pinocchio", _relative(arm.mass_matrix(q), crba), PINOCCHIO_TOL, what),
        Check(
            "forward dynamics (aba)", "Pinocchio", _relative(arm.forward_dynamics(q, dq, tau), aba), PINOCCHIO_TOL, what
        ),
        Check("gravity (computeGeneralizedGravity)", "Pinocchio", _relative(arm.gravity(q), grav), PINOCCHIO_TOL, what),
        Check(
            "Coriolis C dq (computeCoriolisMatrix)",
            "Pinocchio",
            _relative(np.einsum("...ij,...j->...i", ours_c, dq), cdq),
            PINOCCHIO_TOL,
            what,
        ),
        Check(
            "C + C^T = dM/dt (computeCoriolisMatrix)",
            "Pinocchio",
            _relative(ours_c + np.swapaxes(ours_c, -1, -2), csym),
            PINOCCHIO_TOL,
            what,
        ),
        Check("end-effector pose", "Pinocchio", _relative(arm.pose(q), pose), PINOCCHIO_TOL, what),
        Check("end-effector Jacobian", "Pinocchio", _relative(arm.jacobian(q), jac), PINOCCHIO_TOL, what),
    ]


def mujoco_model(arm: SerialArm, timestep: float = 0.001) -> Any:
    """The exported MJCF loaded in MuJoCo (RK4 integrator), without its joint ranges.

    The checks compare the dynamics at any state, and a passive fall may pass a joint limit (twor-sym's
    ``simulate`` does not stop at limits; MuJoCo's range constraint would).
    """
    mujoco = _import("mujoco")
    return mujoco.MjModel.from_xml_string(export_mjcf(arm, timestep=timestep, limits=False))


def mujoco_inverse(arm: SerialArm, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """MuJoCo's ``mj_inverse`` torques for each row of ``(q, dq, ddq)``, shape (N, n)."""
    mujoco = _import("mujoco")
    model = mujoco_model(arm)
    data = mujoco.MjData(model)
    out = np.empty((len(q), arm.n))
    for i in range(len(q)):
        data.qpos[:], data.qvel[:], data.qacc[:] = q[i], dq[i], ddq[i]
        mujoco.mj_inverse(model, data)
        out[i] = data.qfrc_inverse
    return out


def mjcf_change_bound(arm: SerialArm, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> tuple[float, float]:
    """Bounds on how far the MJCF's dynamics may differ from the arm's: (mass-matrix entry, torque), absolute.

    The MJCF adds ``d = MJCF_MIN_INERTIA`` to each link's principal moments and floors each mass at ``d``
    (``twor_sym.export``). An isotropic ``d I`` on link ``i`` adds ``d J_w,i^T J_w,i`` to ``M`` (entries at most
    ``d``: the columns of ``J_w`` are unit axes or zero) and ``d J_w,i^T w_dot_i`` to the torques, with
    ``|w_dot_i| <= sum |ddq| + (sum |dq|)^2``; a mass ``d`` at distance at most ``R`` from the base adds at most
    ``d R^2`` to each entry of ``M``, ``d R^2`` times the same accelerations and ``d |g| R`` to the torques.
    Summed over the ``n`` links, both are what the MuJoCo comparison must allow on top of rounding.
    """
    from twor_sym.export import MJCF_MIN_INERTIA

    d, n = MJCF_MIN_INERTIA, arm.n
    origins = np.linalg.norm(arm.link_poses(q)[..., :3, 3], axis=-1)
    coms = np.linalg.norm(arm.com_positions(q), axis=-1)
    reach = float(max(origins.max(), coms.max())) + 1.0
    gravity = float(np.linalg.norm(arm.model.numpy.model_table(arm.params)["gravity"]))
    accel = float((np.abs(ddq).sum(axis=-1) + np.abs(dq).sum(axis=-1) ** 2).max())
    per_link = d * (1.0 + reach**2)
    return n * per_link, n * (per_link * accel + d * gravity * reach)


def mujoco_checks(arm: SerialArm, samples: int = 100, seed: int = 0) -> list[Check]:
    """mj_inverse, mj_fullM and body positions (centres of mass, tool) of the MJCF in MuJoCo, against twor-sym."""
    mujoco = _import("mujoco")
    model = mujoco_model(arm)
    data = mujoco.MjData(model)
    q, dq, ddq, _ = random_states(arm, samples, seed)
    k = 2 if arm.model.planar else 3
    mass, coms, tool = [], [], []
    for i in range(samples):
        data.qpos[:], data.qvel[:] = q[i], dq[i]
        mujoco.mj_forward(model, data)
        m = np.zeros((arm.n, arm.n))
        mujoco.mj_fullM(model, data, m)
        mass.append(m)
        coms.append(data.xipos[1:, :k].copy())
        tool.append(data.site_xpos[0, :k].copy())
    what = f"{samples} random states, seed {seed}"
    bound_m, bound_tau = mjcf_change_bound(arm, q, dq, ddq)
    ref_tau = mujoco_inverse(arm, q, dq, ddq)
    tol_tau = MUJOCO_TOL + bound_tau / max(float(np.abs(ref_tau).max()), 1e-300)
    tol_m = MUJOCO_TOL + bound_m / max(float(np.abs(np.array(mass)).max()), 1e-300)
    positions_ours = np.concatenate([arm.com_positions(q).reshape(samples, -1), arm.fk(q)], axis=1)
    positions_mj = np.concatenate([np.array(coms).reshape(samples, -1), np.array(tool)], axis=1)
    return [
        Check(
            "inverse dynamics (mj_inverse)",
            "MuJoCo",
            _relative(arm.inverse_dynamics(q, dq, ddq), ref_tau),
            tol_tau,
            what,
        ),
        Check(
            "mass matrix (mj_fullM)",
            "MuJoCo",
            _relative(arm.mass_matrix(q), mass),
            tol_m,
            what,
        ),
        Check(
            "body positions (centres of mass, tool)",
            "MuJoCo",
            _relative(positions_ours, positions_mj),
            MUJOCO_TOL,
            what,
        ),
    ]


def _mujoco_passive(arm: SerialArm, q0: np.ndarray, duration: float, timestep: float, every: float) -> np.ndarray:
    mujoco = _import("mujoco")
    model = mujoco_model(arm, timestep)
    data = mujoco.MjData(model)
    data.qpos[:] = q0
    stride = int(round(every / timestep))
    out = [data.qpos.copy()]
    for _ in range(int(round(duration / every))):
        for _ in range(stride):
            mujoco.mj_step(model, data)
        out.append(data.qpos.copy())
    return np.array(out)


def simulation_check(arm: SerialArm, duration: float = 2.0, q0: Any = None, timestep: float = 5e-4) -> Check:
    """A passive fall from rest, MuJoCo's RK4 against twor-sym's Dormand-Prince, over ``duration`` s.

    The tolerance comes from the integrators: MuJoCo's RK4 has global error ``C h^4``; running it at ``2h`` and
    ``h`` gives ``e(h) ~ |q_2h - q_h| / 15`` (Richardson). twor-sym's adaptive integrator runs at
    rtol = 1e-12, far below that, so the two must agree within ``3 e(h)`` (a factor 3 for the error estimate
    itself), plus 1e-9 rad for the floor of both.
    """
    q0 = np.zeros(arm.n) if q0 is None else np.asarray(q0, dtype=float)
    every = 0.01
    coarse = _mujoco_passive(arm, q0, duration, 2 * timestep, every)
    fine = _mujoco_passive(arm, q0, duration, timestep, every)
    ours = simulate(arm, q0, np.zeros(arm.n), duration, dt=every, rtol=1e-12, atol=1e-13).q
    estimate = float(np.abs(coarse - fine).max()) / 15.0
    error = float(np.abs(ours - fine).max())
    return Check(
        f"passive simulation, {duration:g} s from rest at q = ({', '.join(f'{v:g}' for v in q0)})",
        "MuJoCo",
        error,
        3 * estimate + 1e-9,
        f"max |q| difference, rad; MuJoCo RK4 h = {timestep:g} s (error estimate {estimate:.2e} rad) vs "
        "twor-sym Dormand-Prince rtol 1e-12",
    )


def trajectory_checks(arm: SerialArm, step: float = 0.001) -> list[Check]:
    """The paper's trajectories (Section 5.1 and the Appendix) through MuJoCo's inverse dynamics."""
    t = np.linspace(0.0, 1.0, int(round(1.0 / step)) + 1)
    out = []
    for study in PAPER_TRAJECTORIES_DEG:
        for posture in ("elbow_up", "elbow_down"):
            q, dq, ddq = paper_trajectory(study, posture).evaluate(t)
            err = _relative(arm.inverse_dynamics(q, dq, ddq), mujoco_inverse(arm, q, dq, ddq))
            out.append(
                Check(
                    f"torques along the paper's {STUDY_NAMES[study]}, {posture.replace('_', ' ')}",
                    "MuJoCo",
                    err,
                    MUJOCO_TOL,
                    f"{len(t)} samples over 1 s",
                )
            )
    return out


def run_all(arm: SerialArm, samples: int = 100, seed: int = 0) -> list[Check]:
    """Every check, Pinocchio first; the paper's trajectories for the paper's arm."""
    return [
        *pinocchio_checks(arm, samples, seed),
        *mujoco_checks(arm, samples, seed),
        # A 2 s fall of the 2-R; 1 s of the others, whose falls are chaotic enough (a triple pendulum) that the
        # difference of two accurate integrations grows past the Richardson estimate within 2 s.
        simulation_check(arm, duration=2.0 if isinstance(arm, TwoR) else 1.0),
        *(trajectory_checks(arm) if isinstance(arm, TwoR) else []),
    ]


def format_table(arm: SerialArm, checks: list[Check]) -> str:
    """A Markdown table of the checks, with the parameters used (``twor_sym/templates/verify.md.jinja``)."""
    from twor_sym._templates import environment

    params = ", ".join(f"{k} = {v:g}" for k, v in arm.named_params().items()) or "no named parameters"
    text: str = (
        environment("verify").get_template("verify.md.jinja").render(name=arm.name, params=params, checks=checks)
    )
    return text.rstrip("\n")
