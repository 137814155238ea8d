"""The recursive derivation: kinematics, a customised Newton-Euler, M, G, C and forward dynamics as programs.

Everything here is built in one ``Program`` per arm (``recursion(arm)``), in which each intermediate quantity of
each link is a temporary: the sines and cosines of the joint angles, the link rotations and positions, the
velocities and accelerations of the forward pass, the forces and moments of the backward pass. SymPy's
arithmetic drops the zeros and ones of the D-H table as the program is built (the "customisation" of Khalil and
Kleinfinger), and equal expressions share one temporary. Consecutive parallel revolute joints (standard D-H,
``alpha = 0``) entered from a link turning about a normal axis rotate as one joint through the sum of their angles
(the PUMA's ``S23``, ``C23``), in both passes. Its size is linear in the number of joints for the
inverse dynamics and the gravity torques, quadratic for the mass matrix (composite rigid bodies, or one pass per
column for the standard convention) and cubic for the
Coriolis matrix (the Christoffel symbols, by forward-mode differentiation of the mass matrix program) and the
forward dynamics (an LDL^T solve of ``M ddq = tau - h``, never a symbolic inverse).

Conventions, as in ``derive/model.py``: standard or modified D-H; each link's centre of mass in its own frame,
its inertia about the centre of mass in that frame's axes; gravity a base-frame vector; SI units.

Newton-Euler, in the frame of each link (standard D-H: Luh, Walker and Paul 1980, as in Corke's ``rne``;
modified D-H: Craig, *Introduction to Robotics*, eqs. 6.45-6.53). ``omega``, ``domega``: angular velocity and
acceleration of link i; ``dv``: linear acceleration of the frame-i origin; gravity enters as the base's
acceleration ``-g``; ``f``, ``n``: force and moment on link i from link i-1, the moment taken about the point on
the joint-i axis at the origin of frame i-1 (standard) or i (modified).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

import sympy as sp

from derive.link_terms import cross, euler_moment, u_matrix
from derive.model import ArmModel, Placement
from derive.program import Program
from twor_sym.errors import InvalidArgumentError

Z = sp.Matrix([0, 0, 1])


@dataclass
class Recursion:
    """The program of one arm and the symbols (atoms of the program) that hold each quantity."""

    program: Program
    rotations: list[sp.Matrix]  # R_{i-1}^{i}, 3x3
    offsets: list[sp.Matrix]  # origin of frame i in frame i-1 coordinates (modified) or in frame i (standard)
    base_t: list[sp.Matrix]  # T_0^i, 4x4
    end_t: sp.Matrix  # T_0^n times the arm's tool transform: the end-effector frame, 4x4
    known: dict[sp.Expr, sp.Expr]  # sin/cos of the joint angles -> their temporaries


def _standard_rotation(st: sp.Expr, ct: sp.Expr, sa: sp.Expr, ca: sp.Expr) -> sp.Matrix:
    """``Rz(theta) Rx(alpha)`` from the sines and cosines of theta and alpha (standard D-H)."""
    return sp.Matrix([[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa], [0, sa, ca]])


@cache
def recursion(arm: ArmModel) -> Recursion:
    """The link transforms and poses of ``arm`` in a new program (the start of every other derivation here)."""
    prog = Program()
    known: dict[sp.Expr, sp.Expr] = {}
    rotations, offsets, poses = [], [], []
    current = sp.Matrix(arm.base)
    for row in arm.dh:
        trig = {}
        for f in (sp.sin(row.theta), sp.cos(row.theta)):
            trig[f] = prog.let(f)
            if f.free_symbols & set(arm.q):
                known[f] = trig[f]
        st, ct = trig[sp.sin(row.theta)], trig[sp.cos(row.theta)]
        if isinstance(row, Placement):  # A_i = F_i Rz(theta) Tz(d), F_i any rigid transform
            fixed = sp.Matrix(row.rotation)
            rot = fixed * sp.Matrix([[ct, -st, 0], [st, ct, 0], [0, 0, 1]])
            origin = sp.Matrix(row.translation) + fixed[:, 2] * row.d
            offset = origin
        elif arm.convention == "standard":
            sa, ca = prog.let(sp.sin(row.alpha)), prog.let(sp.cos(row.alpha))
            rot = _standard_rotation(st, ct, sa, ca)
            origin = sp.Matrix([row.a * ct, row.a * st, row.d])  # in frame i-1
            offset = sp.Matrix([row.a, row.d * sa, row.d * ca])  # p*_i: the same vector in frame i
        else:
            sa, ca = prog.let(sp.sin(row.alpha)), prog.let(sp.cos(row.alpha))
            rot = sp.Matrix([[ct, -st, 0], [st * ca, ct * ca, -sa], [st * sa, ct * sa, ca]])
            origin = sp.Matrix([row.a, -sa * row.d, ca * row.d])
            offset = origin
        rot = prog.matrix(rot)
        origin = prog.matrix(origin)
        offset = prog.matrix(offset)
        local = sp.Matrix(sp.BlockMatrix([[rot, origin], [sp.zeros(1, 3), sp.ones(1, 1)]]))
        current = prog.matrix(current * local)
        rotations.append(rot)
        offsets.append(offset)
        poses.append(current)
    end = current if arm.tool == sp.eye(4) else prog.matrix(current * sp.Matrix(arm.tool))
    return Recursion(prog, rotations, offsets, poses, end, known)


def _joint_axes(arm: ArmModel, rec: Recursion) -> list[tuple[sp.Matrix, sp.Matrix]]:
    """``(axis, point on it)`` of each joint in the base frame."""
    frames = [sp.Matrix(arm.base), *rec.base_t] if arm.convention == "standard" else rec.base_t
    return [(f[:3, 2], f[:3, 3]) for f in frames[: arm.n]]


def point_jacobian(arm: ArmModel, point: sp.Matrix, link: int) -> sp.Matrix:
    """Geometric Jacobian ``[v; omega] = J dq`` of a point fixed to ``link`` (1-based), base frame, shape (6, n)."""
    rec = recursion(arm)
    prog = rec.program
    cols = []
    for j, (row, (axis, origin)) in enumerate(zip(arm.dh, _joint_axes(arm, rec)), start=1):
        if j > link:
            cols.append(sp.zeros(6, 1))
        elif row.joint == "revolute":
            cols.append(sp.Matrix([*prog.vector(cross(axis, point - origin)), *axis]))
        else:
            cols.append(sp.Matrix([*axis, 0, 0, 0]))
    return sp.Matrix.hstack(*cols)


@cache
def end_effector_jacobian(arm: ArmModel) -> sp.Matrix:
    """Geometric Jacobian of the end-effector origin, base frame, shape (6, n): rows vx, vy, vz, wx, wy, wz."""
    return point_jacobian(arm, recursion(arm).end_t[:3, 3], arm.n)


@cache
def com_positions(arm: ArmModel) -> tuple[sp.Matrix, ...]:
    """Each link's centre of mass in the base frame, each shape (3, 1), m."""
    rec = recursion(arm)
    return tuple(rec.program.vector(t[:3, :3] * link.com + t[:3, 3]) for t, link in zip(rec.base_t, arm.links))


@cache
def com_velocities(arm: ArmModel) -> tuple[sp.Matrix, ...]:
    """Each link's centre-of-mass velocity in the base frame, each shape (3, 1), m/s."""
    prog = recursion(arm).program
    dq = sp.Matrix(arm.dq)
    return tuple(prog.vector(point_jacobian(arm, p, i)[:3, :] * dq) for i, p in enumerate(com_positions(arm), start=1))


def _link_velocities(arm: ArmModel) -> list[sp.Matrix]:
    """Angular velocity of each link in its own frame, rad/s."""
    rec = recursion(arm)
    prog = rec.program
    omega = sp.zeros(3, 1)
    out = []
    for row, rot, dq in zip(arm.dh, rec.rotations, arm.dq):
        turn = dq if row.joint == "revolute" else 0
        if arm.convention == "standard":
            omega = prog.vector(rot.T * (omega + Z * turn))
        else:
            omega = prog.vector(rot.T * omega + Z * turn)
        out.append(omega)
    return out


@cache
def kinetic_energy(arm: ArmModel) -> sp.Expr:
    """``K = sum_i 1/2 m_i |v_ci|^2 + 1/2 omega_i^T I_i omega_i`` (omega_i in link i's frame), J."""
    prog = recursion(arm).program
    terms = []
    for link, v, w in zip(arm.links, com_velocities(arm), _link_velocities(arm)):
        terms.append(prog.let(link.mass * (v.T * v)[0, 0] / 2))
        terms.append(prog.let((w.T * link.inertia * w)[0, 0] / 2))
    return prog.let(sp.Add(*terms))


@cache
def potential_energy(arm: ArmModel) -> sp.Expr:
    """``V = -sum_i m_i g . p_ci``, zero at the base origin, J."""
    prog = recursion(arm).program
    return prog.let(sp.Add(*[-link.mass * (arm.gravity.T * p)[0, 0] for link, p in zip(arm.links, com_positions(arm))]))


@dataclass
class LinkMotion:
    """The motion of one link in its own frame, from the forward pass of the recursion."""

    omega: sp.Matrix  # angular velocity, rad/s
    domega: sp.Matrix  # angular acceleration, rad/s^2
    u: sp.Matrix  # Khalil's U = S(domega) + S(omega)^2: the acceleration of a point x of the link is dv + U x
    dv: sp.Matrix  # linear acceleration of the frame origin, gravity included as the base's acceleration -g


class _Run(NamedTuple):
    """A run of parallel revolute joints (standard D-H, alpha = 0 between them), entered from a normal axis.

    The entry link's angular velocity is normal to the joints' axes, so that the turn's products are U's.
    """

    omega: sp.Matrix  # the entry link's angular velocity and acceleration, in its frame
    domega: sp.Matrix
    joints: list[int]  # the joints of the run so far
    rate: sp.Expr  # the sum of their rates and of their accelerations
    acceleration: sp.Expr


def link_motions(arm: ArmModel, dq: list[sp.Expr], ddq: list[sp.Expr], gravity: bool) -> list[LinkMotion]:
    """The forward pass of Newton-Euler: every link's velocity and acceleration, in the arm's program."""
    rec = recursion(arm)
    prog = rec.program
    omega, domega = sp.zeros(3, 1), sp.zeros(3, 1)
    u = sp.zeros(3, 3)
    # gravity is a world-frame vector; the recursion starts in frame 0, turned from it by the base rotation
    dv = prog.vector(-(arm.base[:3, :3].T * arm.gravity)) if gravity else sp.zeros(3, 1)
    out = []
    run: _Run | None = None
    for i in range(arm.n):
        row, rot, p = arm.dh[i], rec.rotations[i], rec.offsets[i]
        rt = rot.T
        revolute = row.joint == "revolute"
        if arm.convention == "standard":
            if revolute:
                # Within a run, the joints so far and joint i turn as one joint through the sum of their angles,
                # at the sum of their rates (the S23 = sin(q2 + q3) of the PUMA's closed forms): the rotation
                # from the run's entry link costs as one, and the turn's products are U's (the entry link's
                # omega is normal to the axis, so the axis component of omega_i is the sum of the rates).
                if run is None:
                    w_from, dw_from, joints, r = omega, domega, [i], rt
                    rate, acceleration = dq[i], ddq[i]
                else:
                    w_from, dw_from, joints = run.omega, run.domega, [*run.joints, i]
                    r = _composite_rotation(arm, joints).T
                    rate, acceleration = prog.let(run.rate + dq[i]), prog.let(run.acceleration + ddq[i])
                # omega_{i-1} x z dq_i, taken in frame i: (R^T omega_{i-1}) x (R^T z) dq_i. Its products are
                # those of U when the previous link turns about an axis normal to this one.
                w_rot, axis = prog.vector(r * w_from), rt * Z
                w_new = prog.vector(w_rot + axis * rate)
                turn = prog.vector(cross(w_rot, axis * rate))  # held, so that U's products find them
                dw_rot = prog.vector(r * dw_from)  # held: U's entries may cancel the turn against it
                dw_new = prog.vector(dw_rot + axis * acceleration + turn)
                u_new = u_matrix(prog, w_new, dw_new)
                dv = prog.vector(rt * dv + u_new * p)
                entered = w_from[2] == 0 and not w_from.is_zero_matrix
                parallel = arm.dh_rows[i].alpha == 0
                run = _Run(w_from, dw_from, joints, rate, acceleration) if parallel and entered else None
            else:
                run = None
                w_new = prog.vector(rt * omega)
                dw_new = prog.vector(rt * domega)
                u_new = u_matrix(prog, w_new, dw_new)
                slide = prog.vector(rt * Z * dq[i])
                dv = prog.vector(rt * (dv + Z * ddq[i]) + u_new * p + 2 * cross(w_new, slide))
        else:
            carried = prog.vector(rt * (u * p + dv))
            w_rot = prog.vector(rt * omega)
            if revolute:
                w_new = prog.vector(w_rot + Z * dq[i])
                turn = prog.vector(cross(w_rot, Z * dq[i]))  # held, so that U's products find them
                dw_rot = prog.vector(rt * domega)  # held: U's entries may cancel the turn against it
                dw_new = prog.vector(dw_rot + turn + Z * ddq[i])
                dv = carried
            else:
                w_new, dw_new = w_rot, prog.vector(rt * domega)
                dv = prog.vector(carried + 2 * cross(w_new, Z * dq[i]) + Z * ddq[i])
            u_new = u_matrix(prog, w_new, dw_new)
        omega, domega, u = w_new, dw_new, u_new
        out.append(LinkMotion(omega, domega, u, dv))
    return out


def _composite_rotation(arm: ArmModel, joints: list[int]) -> sp.Matrix:
    """``R_j1 R_j2 ... R_jk = Rz(theta_j1 + ... + theta_jk) Rx(alpha_jk)`` (standard D-H, alpha = 0 before jk).

    One joint's rotation when ``joints`` is one joint; else its sine and cosine are the composite angle's, new
    temporaries of the arm's program (and known to its derivatives).
    """
    rec = recursion(arm)
    if len(joints) == 1:
        return rec.rotations[joints[0]]
    prog = rec.program
    angle = sp.Add(*[arm.dh[j].theta for j in joints])
    st, ct = prog.let(sp.sin(angle)), prog.let(sp.cos(angle))
    rec.known.update({sp.sin(angle): st, sp.cos(angle): ct})
    last = rec.rotations[joints[-1]]
    return _standard_rotation(st, ct, last[2, 1], last[2, 2])


def _in_parallel_run(arm: ArmModel, i: int) -> bool:
    """Joint i and the joints before it back to one with ``alpha != 0`` are revolute with ``alpha = 0``."""
    rows = arm.dh_rows
    if rows[i].joint != "revolute" or rows[i].alpha != 0:
        return False
    for row in reversed(rows[:i]):
        if row.alpha != 0:
            return True
        if row.joint != "revolute":
            return False
    return False  # the run starts at the base: its moments' x, y never reach a torque (a planar arm)


def transmit(
    arm: ArmModel, forces: list[sp.Matrix], moments: list[sp.Matrix], points: list[sp.Matrix]
) -> list[sp.Expr]:
    """The backward pass of Newton-Euler: joint torques (N m) or forces (N) from each link's inertial wrench.

    ``forces[i]`` acts at ``points[i]`` (frame i+1 coordinates, m) and ``moments[i]`` is the moment about that
    point, both in link i+1's frame; zero wrenches add no terms.
    """
    rec = recursion(arm)
    prog = rec.program
    n = arm.n
    tau: list[sp.Expr] = [sp.S.Zero] * n
    f_next, n_next = sp.zeros(3, 1), sp.zeros(3, 1)
    # Where joint i+1 is in a run of parallel joints (``_in_parallel_run``; standard D-H), the moment of link i+1
    # is kept as terms (joints, v), n_{i+1} = sum R(joints) v with R([]) = 1, and R_{i+1} n_{i+1} rotates each term
    # through one composite angle. Only x and y are rotated (R_{i+1} = Rz keeps z), and the torque of joint i+1
    # reads only z, so the terms are never summed in frame i+1: where one component of R_{i+1} n_{i+1} is needed
    # (the PUMA's joint 1 reads y) this saves rotations, and where both are, it costs the same.
    terms: list[tuple[list[int], sp.Matrix]] | None = None
    for i in reversed(range(n)):
        row, p, point = arm.dh[i], rec.offsets[i], points[i]
        rot_next = rec.rotations[i + 1] if i + 1 < n else sp.eye(3)
        f_carried = prog.vector(rot_next * f_next)
        if terms is None:
            n_carried = prog.vector(rot_next * n_next)
        else:
            carried = [([i + 1, *joints], v) for joints, v in terms]
            xy = sum((_composite_rotation(arm, joints) * v for joints, v in carried), sp.zeros(3, 1))
            n_carried = sp.Matrix([prog.let(xy[0]), prog.let(xy[1]), n_next[2]])
        f_next = prog.vector(f_carried + forces[i])
        if arm.convention == "standard":
            if point.is_zero_matrix:  # p x f_carried + p x force = p x f_i: one cross product, with f_i's sums
                local = cross(p, f_next) + moments[i]
            else:
                local = cross(p, f_carried) + cross(p + point, forces[i]) + moments[i]
            if i + 1 < n and _in_parallel_run(arm, i):
                local = prog.vector(local)
                rest = carried if terms is not None else [([i + 1], n_next)]
                terms = [([], local), *rest]
            else:
                terms = None
            moment = n_carried + local
            axis = rec.rotations[i].T * Z
        else:
            p_next = rec.offsets[i + 1] if i + 1 < n else sp.zeros(3, 1)
            moment = moments[i] + n_carried + cross(point, forces[i]) + cross(p_next, f_carried)
            axis = Z
        n_next = prog.vector(moment)
        carrier = n_next if row.joint == "revolute" else f_next
        tau[i] = prog.let((carrier.T * axis)[0, 0])
    return tau


def rnea(arm: ArmModel, dq: list[sp.Expr], ddq: list[sp.Expr], gravity: bool) -> list[sp.Expr]:
    """Joint torques (N m) or forces (N) by the recursive Newton-Euler algorithm, in the arm's program.

    ``dq`` and ``ddq`` may hold zeros (the recursion then drops every term they would feed); ``gravity``
    includes the base acceleration ``-g``. Each link's wrench is taken at its centre of mass.
    """
    prog = recursion(arm).program
    forces, moments = [], []
    for link, motion in zip(arm.links, link_motions(arm, dq, ddq, gravity)):
        dvc = prog.vector(motion.dv + motion.u * link.com)
        inertia = link.inertia
        forces.append(prog.vector(link.mass * dvc))
        moments.append(euler_moment(prog, inertia, motion.omega, motion.domega))
    return transmit(arm, forces, moments, [link.com for link in arm.links])


@cache
def inverse_dynamics(arm: ArmModel) -> tuple[sp.Expr, ...]:
    """``tau = M(q) ddq + C(q, dq) dq + G(q)`` by Newton-Euler, shape (n,), N m (revolute) or N (prismatic)."""
    return tuple(rnea(arm, list(arm.dq), list(arm.ddq), gravity=True))


@cache
def inverse_dynamics_partials(arm: ArmModel) -> tuple[sp.Expr, ...]:
    """``d tau / d q`` and ``d tau / d dq`` by forward-mode differentiation of the Newton-Euler program.

    Flattened from shape (2, n, n): entry ``[0, i, j]`` is ``d tau_i / d q_j``, entry ``[1, i, j]`` is
    ``d tau_i / d dq_j`` (``d tau / d ddq`` is ``M``). Each column is one forward direction (``2 n``
    directions, taken in one walk over the program: ``Program.derivatives``), reusing the sines and cosines the
    program already holds (``Recursion.known``).
    """
    rec = recursion(arm)
    prog = rec.program
    tau = inverse_dynamics(arm)
    n = arm.n
    columns = prog.derivatives(tau, [*arm.q, *arm.dq], rec.known)
    by_q, by_dq = columns[:n], columns[n:]
    return tuple(col[j][i] for col in (by_q, by_dq) for i in range(n) for j in range(n))


@cache
def gravity_torques(arm: ArmModel) -> tuple[sp.Expr, ...]:
    """``G(q)``: Newton-Euler at rest with no acceleration, shape (n,), N m."""
    zero = [sp.S.Zero] * arm.n
    return tuple(rnea(arm, zero, zero, gravity=True))


@cache
def bias_torques(arm: ArmModel) -> tuple[sp.Expr, ...]:
    """``h(q, dq) = C dq + G``: Newton-Euler with no acceleration, shape (n,), N m."""
    return tuple(rnea(arm, list(arm.dq), [sp.S.Zero] * arm.n, gravity=True))


@cache
def mass_matrix(arm: ArmModel) -> sp.Matrix:
    """``M(q)``, shape (n, n), kg m^2: by composite rigid bodies or by Newton-Euler columns, whichever costs less.

    Both are built in the arm's program (the one not chosen is pruned away with everything else no output
    reads). The composite-rigid-body form (``_composite_mass_matrix``) serves arms whose joint ``i`` turns about
    frame ``i``'s own ``z`` axis (modified D-H, a URDF's placements) and is the cheaper for most of them (the
    Panda's: 196 multiplications and 155 additions, the columns' 712 and 488). The columns
    (``_column_mass_matrix``) keep the standard convention's runs of parallel joints (the PUMA's ``S23``).
    """
    from derive.program import arithmetic_count, prune

    columns = _column_mass_matrix(arm)
    if arm.convention == "standard" and not any(isinstance(r, Placement) for r in arm.dh):
        return columns
    composite = _composite_mass_matrix(arm)
    assignments = recursion(arm).program.assignments

    def cost(m: sp.Matrix) -> int:
        outputs = [m[i, j] for j in range(arm.n) for i in range(j + 1)]
        return sum(arithmetic_count(prune(assignments, outputs), outputs)[:2])

    return composite if cost(composite) < cost(columns) else columns


def _column_mass_matrix(arm: ArmModel) -> sp.Matrix:
    """``M(q)``: column j is Newton-Euler at rest, without gravity, with ``ddq = e_j``.

    Only the upper triangle is computed (``M[i, j]`` for ``i <= j``); the lower is its mirror.
    """
    n = arm.n
    m = sp.zeros(n, n)
    zero = [sp.S.Zero] * n
    for j in range(n):
        unit = [sp.S.One if k == j else sp.S.Zero for k in range(n)]
        column = rnea(arm, zero, unit, gravity=False)
        for i in range(j + 1):
            m[i, j] = m[j, i] = column[i]
    return m


def _joint_turn(arm: ArmModel, i: int) -> tuple[sp.Matrix, sp.Expr, sp.Expr]:
    """``R_{i-1}^{i} = F Rz(theta_i)``: the fixed rotation ``F`` and the program's sine and cosine of ``theta_i``.

    Modified D-H: ``F = Rx(alpha_i)``; a placement: its rotation. Only where joint ``i`` turns about frame ``i``'s
    ``z`` axis through its origin (not the standard convention's D-H rows).
    """
    prog = recursion(arm).program
    row = arm.dh[i]
    st, ct = prog.let(sp.sin(row.theta)), prog.let(sp.cos(row.theta))
    if isinstance(row, Placement):
        return sp.Matrix(row.rotation), st, ct
    sa, ca = prog.let(sp.sin(row.alpha)), prog.let(sp.cos(row.alpha))
    return sp.Matrix([[1, 0, 0], [0, ca, -sa], [0, sa, ca]]), st, ct


def _composite_mass_matrix(arm: ArmModel) -> sp.Matrix:
    """``M(q)`` by the composite-rigid-body algorithm, in frame coordinates.

    Walker and Orin (1982); Featherstone, *Rigid Body Dynamics Algorithms*, ch. 6.

    Backward: the links ``i..n`` as one body in frame ``i`` about its origin: mass, first moment ``h`` and inertia
    ``J``, each link's own plus the next composite turned by ``R_{i-1}^{i} = F Rz(theta)`` (``Rz`` conjugates the
    inertia through ``cos 2theta`` and ``sin 2theta``: 11 multiplications; ``F`` costs nothing when it is a signed
    permutation) and moved to the new origin by the parallel-axis theorem with its first moment. Column ``j``: the
    wrench that a unit acceleration of joint ``j`` asks of that body (revolute: force ``z x h``, moment ``J z``;
    prismatic: force ``m z``, moment ``h x z``), carried back frame by frame; ``M[i, j]`` is its component along
    joint ``i``'s axis.
    """
    rec = recursion(arm)
    prog = rec.program
    n = arm.n
    turns = [_joint_turn(arm, i) for i in range(n)]
    eye = sp.eye(3)

    def turned_vector(i: int, v: sp.Matrix) -> sp.Matrix:
        fixed, st, ct = turns[i]
        return prog.vector(fixed * sp.Matrix([ct * v[0] - st * v[1], st * v[0] + ct * v[1], v[2]]))

    def turned_inertia(i: int, j: sp.Matrix) -> sp.Matrix:
        fixed, st, ct = turns[i]
        c2, s2 = prog.let(ct * ct - st * st), prog.let(2 * st * ct)
        mean, half = prog.let((j[0, 0] + j[1, 1]) / 2), prog.let((j[0, 0] - j[1, 1]) / 2)
        u, v = prog.let(half * c2 - j[0, 1] * s2), prog.let(half * s2 + j[0, 1] * c2)
        xz, yz = prog.let(ct * j[0, 2] - st * j[1, 2]), prog.let(st * j[0, 2] + ct * j[1, 2])
        rz = sp.Matrix([[mean + u, v, xz], [v, mean - u, yz], [xz, yz, j[2, 2]]])
        return prog.matrix(fixed * rz * fixed.T)

    masses: list[sp.Expr] = [sp.S.Zero] * n
    firsts: list[sp.Matrix] = [sp.zeros(3, 1)] * n
    inertias: list[sp.Matrix] = [sp.zeros(3, 3)] * n
    for i in reversed(range(n)):
        link = arm.links[i]
        c = sp.Matrix(link.com)
        mass = link.mass
        first = mass * c
        inertia = sp.Matrix(link.inertia) + mass * ((c.T * c)[0, 0] * eye - c * c.T)
        if i + 1 < n:
            p = rec.offsets[i + 1]  # origin of frame i+1 in frame i
            h = turned_vector(i + 1, firsts[i + 1])
            j = turned_inertia(i + 1, inertias[i + 1])
            m_next = masses[i + 1]
            mp = prog.vector(m_next * p)
            mass = mass + m_next
            first = first + h + mp
            shift = ((p.T * mp)[0, 0] + 2 * (p.T * h)[0, 0]) * eye - p * mp.T - p * h.T - h * p.T
            inertia = inertia + j + shift
        masses[i] = prog.let(mass)
        firsts[i] = prog.vector(first)
        symmetric = [inertia[min(r, k), max(r, k)] for r in range(3) for k in range(3)]  # the upper triangle, held
        inertias[i] = prog.matrix(sp.Matrix(3, 3, symmetric))
    m = sp.zeros(n, n)
    for j in range(n):
        h, jj = firsts[j], inertias[j]
        if arm.dh[j].joint == "revolute":
            force, moment = sp.Matrix([-h[1], h[0], 0]), jj[:, 2]
        else:
            force, moment = sp.Matrix([0, 0, masses[j]]), sp.Matrix([h[1], -h[0], 0])
        for i in range(j, -1, -1):
            m[i, j] = m[j, i] = prog.let(moment[2] if arm.dh[i].joint == "revolute" else force[2])
            if i == 0:
                break
            force_back = turned_vector(i, force)
            moment = prog.vector(turned_vector(i, moment) + cross(rec.offsets[i], force_back))
            force = force_back
    return m


@cache
def coriolis_matrix(arm: ArmModel) -> sp.Matrix:
    """``C(q, dq)`` from the Christoffel symbols of ``M`` (so ``dM/dt - 2C`` is skew-symmetric), shape (n, n).

    ``C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) dq_k``; each ``dM/dq_k`` is the forward-mode
    derivative of the mass-matrix program.
    """
    rec = recursion(arm)
    prog = rec.program
    n = arm.n
    m = mass_matrix(arm)
    entries = [m[i, j] for i in range(n) for j in range(i, n)]
    derivs = []
    # every dM/dq_k in one walk over the program (Program.derivatives), not one walk per joint
    for flat in prog.derivatives(entries, list(arm.q), rec.known):
        dk = sp.zeros(n, n)
        it = iter(flat)
        for i in range(n):
            for j in range(i, n):
                dk[i, j] = dk[j, i] = next(it)
        derivs.append(dk)
    c = sp.zeros(n, n)
    half = sp.Rational(1, 2)
    for i in range(n):
        for j in range(n):
            c[i, j] = prog.let(
                sp.Add(*[half * (derivs[k][i, j] + derivs[j][i, k] - derivs[i][j, k]) * arm.dq[k] for k in range(n)])
            )
    return c


@cache
def _ldl(arm: ArmModel) -> tuple[list[list[sp.Expr]], list[sp.Expr], list[sp.Expr]]:
    """``M = L D L^T``, generated: the unit lower triangle ``L``, the pivots ``D`` and their reciprocals.

    ``M`` is symmetric positive definite for a physical arm, so the factorisation needs no pivoting; the
    runtime refuses models whose ``M`` is not positive definite.
    """
    prog = recursion(arm).program
    n = arm.n
    m = mass_matrix(arm)
    lower = [[sp.S.Zero] * n for _ in range(n)]
    diag: list[sp.Expr] = [sp.S.Zero] * n
    inverse: list[sp.Expr] = [sp.S.Zero] * n
    for j in range(n):
        diag[j] = prog.let(m[j, j] - sp.Add(*[lower[j][k] ** 2 * diag[k] for k in range(j)]))
        if diag[j] == 0:
            raise InvalidArgumentError(
                f"invalid model: {arm.name}: the mass matrix is singular for every q (pivot {j + 1} of its LDL^T "
                f"factorisation is 0): joint {j + 1} moves no mass or inertia that the other joints do not; give "
                "the links beyond it a mass off its axis or an inertia about it"
            )
        inverse[j] = prog.let(1 / diag[j])
        for i in range(j + 1, n):
            lower[i][j] = prog.let(
                (m[i, j] - sp.Add(*[lower[i][k] * lower[j][k] * diag[k] for k in range(j)])) * inverse[j]
            )
    return lower, diag, inverse


@cache
def forward_dynamics(arm: ArmModel) -> tuple[sp.Expr, ...]:
    """``ddq`` solving ``M ddq = tau - h`` by the generated LDL^T factorisation of ``M`` (``_ldl``), (n,), rad/s^2."""
    prog = recursion(arm).program
    n = arm.n
    h = bias_torques(arm)
    rhs = [prog.let(t - b) for t, b in zip(arm.tau, h)]
    lower, diag, _ = _ldl(arm)  # after the right-hand side, as the program has always held them
    y: list[sp.Expr] = [sp.S.Zero] * n
    for i in range(n):
        y[i] = prog.let(rhs[i] - sp.Add(*[lower[i][k] * y[k] for k in range(i)]))
    x: list[sp.Expr] = [sp.S.Zero] * n
    for i in reversed(range(n)):
        x[i] = prog.let(y[i] / diag[i] - sp.Add(*[lower[k][i] * x[k] for k in range(i + 1, n)]))
    return tuple(x)


@cache
def inverse_mass_matrix(arm: ArmModel) -> sp.Matrix:
    """``M^-1 = L^-T D^-1 L^-1`` from the generated factorisation (``_ldl``), shape (n, n), symmetric.

    ``W = L^-1`` is unit lower triangular (``W_ij = -sum_{j <= k < i} L_ik W_kj``), and
    ``(M^-1)_ab = sum_{k >= max(a, b)} W_ka W_kb / D_k``: about ``n^3 / 3`` multiplications.
    """
    prog = recursion(arm).program
    n = arm.n
    lower, _, inverse = _ldl(arm)
    w = [[sp.S.One if i == j else sp.S.Zero for j in range(n)] for i in range(n)]
    for j in range(n):
        for i in range(j + 1, n):
            w[i][j] = prog.let(-sp.Add(*[lower[i][k] * w[k][j] for k in range(j, i)]))
    out = sp.zeros(n, n)
    for a in range(n):
        for b in range(a, n):
            out[a, b] = out[b, a] = prog.let(sp.Add(*[w[k][a] * w[k][b] * inverse[k] for k in range(b, n)]))
    return out


@cache
def forward_dynamics_partials(arm: ArmModel) -> tuple[sp.Expr, ...]:
    """``d ddq / d q``, ``d ddq / d dq`` and ``d ddq / d tau = M^-1`` of the forward dynamics, from shape (3, n, n).

    Differentiating ``ID(q, dq, FD(q, dq, tau)) = tau`` gives ``d FD/d x = -M^-1 d ID/d x`` with ``d ID/d x`` the
    partial derivative at ``ddq = FD(q, dq, tau)``: the inverse dynamics at the generated accelerations, its
    program differentiated forward in ``q`` and ``dq`` with those accelerations held (``Program.derivatives``),
    and the products with ``M^-1`` (``inverse_mass_matrix``). Entry ``[0, i, j]`` is ``d ddq_i / d q_j``,
    ``[1, i, j]`` is ``d ddq_i / d dq_j``, ``[2, i, j]`` is ``(M^-1)_ij``.
    """
    rec = recursion(arm)
    prog = rec.program
    n = arm.n
    ddq = list(forward_dynamics(arm))
    minv = inverse_mass_matrix(arm)
    tau = rnea(arm, list(arm.dq), ddq, gravity=True)
    held = set().union(*(sp.sympify(x).free_symbols for x in ddq))  # the temporaries holding FD
    columns = prog.derivatives(tau, [*arm.q, *arm.dq], rec.known, held)
    out = []
    for block in (columns[:n], columns[n:]):  # block[j][k] = d ID_k / d x_j
        for i in range(n):
            for j in range(n):
                out.append(prog.let(-sp.Add(*[minv[i, k] * block[j][k] for k in range(n)])))
    return (*out, *minv)


_CACHED = (
    recursion,
    end_effector_jacobian,
    com_positions,
    com_velocities,
    kinetic_energy,
    potential_energy,
    inverse_dynamics,
    inverse_dynamics_partials,
    gravity_torques,
    bias_torques,
    mass_matrix,
    coriolis_matrix,
    _ldl,
    forward_dynamics,
    inverse_mass_matrix,
    forward_dynamics_partials,
)


def clear_caches() -> None:
    """Forget every derived program, so that the next derivation builds its program afresh, in its own order.

    The temporaries are numbered in the order quantities are first asked for, so code generation starts from
    a clear cache: the generated text then never depends on what was derived before in the same process.
    """
    for fn in _CACHED:
        fn.cache_clear()
