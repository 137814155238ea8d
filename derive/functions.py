"""The set of numeric functions generated for a model: one ``FunctionSpec`` per function, backend-neutral.

Every generated function takes its state inputs first, in the order ``q, dq, ddq, tau`` (or ``p`` for inverse
kinematics), and the physical parameters last as one vector ``params`` in ``ArmModel.params`` order.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass

import sympy as sp

from derive import dynamics, ik, kinematics
from derive.model import ArmModel


@dataclass(frozen=True)
class Argument:
    """One input: its name, its symbols (in order) and a description with units."""

    name: str
    symbols: tuple[sp.Symbol, ...]
    doc: str


@dataclass(frozen=True)
class FunctionSpec:
    """A generated function: inputs, one output (flattened row-major) of ``shape``, and its documentation."""

    name: str
    summary: str
    derivation: str
    inputs: tuple[Argument, ...]
    output_name: str
    output_doc: str
    shape: tuple[int, ...]
    exprs: tuple[sp.Expr, ...]
    guard: str = ""  # a scalar function of the same inputs that must be >= 0 for the compiled path to run

    @property
    def matrix_shape(self) -> tuple[int, int]:
        """The output as a 2-D matrix (CasADi's layout): a vector is a column, (k, r, c) becomes (k*r, c)."""
        if not self.shape:
            return (1, 1)
        if len(self.shape) == 1:
            return (self.shape[0], 1)
        return (self.size // self.shape[-1], self.shape[-1])

    @property
    def size(self) -> int:
        """Number of scalar outputs."""
        out = 1
        for s in self.shape:
            out *= s
        return out


def _doc_of(fn: Callable[..., object]) -> str:
    return f"derive.{fn.__module__.split('.')[-1]}.{fn.__name__}: {inspect.getdoc(fn) or ''}"


def _flat(m: sp.MatrixBase) -> tuple[sp.Expr, ...]:
    return tuple(sp.sympify(e) for e in m)


def function_specs(arm: ArmModel) -> tuple[FunctionSpec, ...]:
    """All generated functions of ``arm``, in a fixed order."""
    n = arm.n
    params = Argument("params", arm.params, "physical parameters " + ", ".join(str(p) for p in arm.params))
    q = Argument("q", arm.q, "joint positions, rad")
    dq = Argument("dq", arm.dq, "joint velocities, rad/s")
    ddq = Argument("ddq", arm.ddq, "joint accelerations, rad/s^2")
    tau = Argument("tau", arm.tau, "joint torques, N m")
    rows = [0, 1] if arm.planar else [0, 1, 2]
    axes = "xy"[: len(rows)] if arm.planar else "xyz"
    poses = kinematics.base_T_links(arm)
    coms = kinematics.com_positions(arm)
    com_vel = kinematics.com_velocities(arm)
    jac = kinematics.geometric_jacobian(arm)
    jac_rows = rows if arm.planar else list(range(6))
    k = len(rows)
    specs = [
        FunctionSpec(
            "pose",
            "Pose of the end-effector frame n in the base frame, T_0^n (rotation, translation in m).",
            _doc_of(kinematics.base_T_links),
            (q, params),
            "base_T_ee",
            "homogeneous transform",
            (4, 4),
            _flat(poses[-1]),
        ),
        FunctionSpec(
            "link_poses",
            "Pose of every link frame i in the base frame, T_0^i, stacked over i.",
            _doc_of(kinematics.base_T_links),
            (q, params),
            "base_T_links",
            "homogeneous transforms",
            (n, 4, 4),
            tuple(e for t in poses for e in _flat(t)),
        ),
        FunctionSpec(
            "fk",
            f"End-effector position ({', '.join(axes)}) in the base frame, m.",
            _doc_of(kinematics.end_effector_position),
            (q, params),
            "p",
            "position, m",
            (k,),
            tuple(kinematics.end_effector_position(arm)[r] for r in rows),
        ),
        *(
            [
                FunctionSpec(
                    "end_effector_angle",
                    "Orientation of the end-effector frame about z, phi = sum of the joint angles (not wrapped), rad.",
                    _doc_of(kinematics.end_effector_angle),
                    (q, params),
                    "phi",
                    "angle, rad",
                    (),
                    (kinematics.end_effector_angle(arm),),
                )
            ]
            if arm.planar
            else []
        ),
        FunctionSpec(
            "jacobian",
            "End-effector Jacobian: linear velocity = J(q) dq"
            + (" (x, y rows)." if arm.planar else "; rows vx, vy, vz, wx, wy, wz."),
            _doc_of(kinematics.geometric_jacobian),
            (q, params),
            "J",
            "Jacobian, m/rad",
            (len(jac_rows), n),
            tuple(jac[r, c] for r in jac_rows for c in range(n)),
        ),
        FunctionSpec(
            "com_positions",
            f"Centre of mass of every link in the base frame, ({', '.join(axes)}), m.",
            _doc_of(kinematics.com_positions),
            (q, params),
            "p_com",
            "positions, m, one row per link",
            (n, k),
            tuple(c[r] for c in coms for r in rows),
        ),
        FunctionSpec(
            "com_velocities",
            f"Velocity of every link's centre of mass, ({', '.join(axes)}), m/s.",
            _doc_of(kinematics.com_velocities),
            (q, dq, params),
            "v_com",
            "velocities, m/s, one row per link",
            (n, k),
            tuple(v[r] for v in com_vel for r in rows),
        ),
        FunctionSpec(
            "mass_matrix",
            "Joint-space mass matrix M(q), kg m^2.",
            _doc_of(dynamics.mass_matrix),
            (q, params),
            "M",
            "symmetric positive definite matrix",
            (n, n),
            _flat(dynamics.mass_matrix(arm)),
        ),
        FunctionSpec(
            "coriolis",
            "Coriolis matrix C(q, dq) from the Christoffel symbols: tau = M ddq + C dq + G.",
            _doc_of(dynamics.coriolis_matrix),
            (q, dq, params),
            "C",
            "matrix, kg m^2/s",
            (n, n),
            _flat(dynamics.coriolis_matrix(arm)),
        ),
        FunctionSpec(
            "gravity",
            "Gravity torques G(q) = dV/dq, N m.",
            _doc_of(dynamics.gravity_vector),
            (q, params),
            "G",
            "torques, N m",
            (n,),
            _flat(dynamics.gravity_vector(arm)),
        ),
        FunctionSpec(
            "inverse_dynamics",
            "Joint torques from the Euler-Lagrange equations, N m.",
            _doc_of(dynamics.euler_lagrange_torques),
            (q, dq, ddq, params),
            "tau",
            "torques, N m",
            (n,),
            _flat(dynamics.euler_lagrange_torques(arm)),
        ),
        FunctionSpec(
            "forward_dynamics",
            "Joint accelerations ddq = M^-1 (tau - C dq - G), rad/s^2.",
            _doc_of(dynamics.forward_dynamics),
            (q, dq, tau, params),
            "ddq",
            "accelerations, rad/s^2",
            (n,),
            _flat(dynamics.forward_dynamics(arm)),
        ),
        FunctionSpec(
            "kinetic_energy",
            "Total kinetic energy K = sum K_i, J.",
            _doc_of(dynamics.kinetic_energies),
            (q, dq, params),
            "K",
            "energy, J",
            (),
            (dynamics.kinetic_energy(arm),),
        ),
        FunctionSpec(
            "potential_energy",
            "Total potential energy V = sum m_i g y_ci (zero at y = 0), J.",
            _doc_of(dynamics.potential_energies),
            (q, params),
            "V",
            "energy, J",
            (),
            (dynamics.potential_energy(arm),),
        ),
    ]
    if arm.closed_form_ik:
        target = Argument("p", ik.ik_target_symbols(), "end-effector target (x, y) in the base frame, m")
        specs.append(
            FunctionSpec(
                "reach_margin",
                "Distance of the target inside the reachable annulus plus the tolerance, m: >= 0 when reachable.",
                _doc_of(ik.reach_margin),
                (target, params),
                "margin",
                "m",
                (),
                (ik.reach_margin(arm),),
            )
        )
        for elbow, rule in (("up", "theta2 <= 0"), ("down", "theta2 >= 0")):
            specs.append(
                FunctionSpec(
                    f"ik_elbow_{elbow}",
                    f"Inverse kinematics, elbow {elbow} ({rule}), angles in (-pi, pi].",
                    _doc_of(ik.inverse_kinematics_2r),
                    (target, params),
                    "q",
                    "joint angles, rad",
                    (2,),
                    _flat(ik.inverse_kinematics_2r(arm, elbow)),
                    guard="reach_margin",
                )
            )
    for spec in specs:
        if len(spec.exprs) != spec.size:
            raise AssertionError(f"{spec.name}: {len(spec.exprs)} expressions for shape {spec.shape}")
    return tuple(specs)
