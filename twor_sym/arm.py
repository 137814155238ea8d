"""``TwoR``: the planar 2-R arm, evaluated with the generated functions.

Conventions (as derived in ``derive/``): standard D-H (the paper's Table 1), angles in rad, SI units, gravity
along the base -y axis, ``V = sum m_i g y_ci`` (zero at y = 0), ``tau = M(q) ddq + C(q, dq) dq + G(q)``.
Every method accepts any leading batch shape; state arrays have last axis 2 and their leading shapes broadcast.
"""

from __future__ import annotations

import functools
from types import ModuleType
from typing import Any

import numpy as np

from twor_sym import backends
from twor_sym._validate import as_array, batch_shape, check_parameter
from twor_sym.errors import UnreachableTargetError

ELBOWS = ("up", "down")
# The state inputs of each generated function that TwoR exposes as a method of the same name.
STATE_ARGUMENTS: dict[str, tuple[str, ...]] = {
    "fk": ("q",),
    "pose": ("q",),
    "link_poses": ("q",),
    "end_effector_angle": ("q",),
    "jacobian": ("q",),
    "com_positions": ("q",),
    "com_velocities": ("q", "dq"),
    "mass_matrix": ("q",),
    "coriolis": ("q", "dq"),
    "gravity": ("q",),
    "inverse_dynamics": ("q", "dq", "ddq"),
    "forward_dynamics": ("q", "dq", "tau"),
    "kinetic_energy": ("q", "dq"),
    "potential_energy": ("q",),
}


class TwoR:
    """The planar 2-R arm of the paper, with any physical parameters.

    Parameters
    ----------
    l1, l2 : float
        Link lengths (D-H a_1, a_2), m, > 0.
    m1, m2 : float
        Link masses, kg, > 0.
    lc1, lc2 : float or None
        Distance of each link's centre of mass from its joint along the link, m; ``None`` puts it at the link end
        (the paper's point masses).
    I1, I2 : float
        Inertia of each link about its centre of mass, about z, kg m^2, >= 0.
    g : float
        Gravitational acceleration along the base -y axis, m/s^2, >= 0.

    Examples
    --------
    >>> arm = TwoR()                       # the paper's arm
    >>> arm.fk([0.0, 0.0]).tolist()        # the home position
    [2.0, 0.0]
    """

    def __init__(
        self,
        l1: float = backends.DEFAULT_PARAMS["l1"],
        l2: float = backends.DEFAULT_PARAMS["l2"],
        m1: float = backends.DEFAULT_PARAMS["m1"],
        m2: float = backends.DEFAULT_PARAMS["m2"],
        lc1: float | None = None,
        lc2: float | None = None,
        I1: float = backends.DEFAULT_PARAMS["I1"],  # noqa: N803 - the physics name
        I2: float = backends.DEFAULT_PARAMS["I2"],  # noqa: N803
        g: float = backends.DEFAULT_PARAMS["g"],
    ) -> None:
        values = {
            "l1": check_parameter("l1", l1, "positive"),
            "l2": check_parameter("l2", l2, "positive"),
            "m1": check_parameter("m1", m1, "positive"),
            "m2": check_parameter("m2", m2, "positive"),
            "lc1": check_parameter("lc1", l1 if lc1 is None else lc1, "finite"),
            "lc2": check_parameter("lc2", l2 if lc2 is None else lc2, "finite"),
            "I1": check_parameter("I1", I1, "nonnegative"),
            "I2": check_parameter("I2", I2, "nonnegative"),
            "g": check_parameter("g", g, "nonnegative"),
        }
        self._values = values
        self._params = np.array([values[name] for name in backends.PARAM_NAMES], dtype=np.float64)
        self._params.setflags(write=False)
        self._numpy: ModuleType = backends.numpy_module()
        # The compiled generated functions: each returns NotImplemented unless every input is a finite,
        # C-contiguous float64 array of one shape, and then the validated path (``_call``) runs.
        fast = backends.fast_module()
        self._compiled = fast is not None
        self._fast: Any = fast if fast is not None else backends.NotCompiled()
        if fast is not None:
            # Each method becomes one C call: the compiled function bound to these parameters, which falls back
            # to the validated path (``_call``) for any input it declines. The methods below document them.
            for name in STATE_ARGUMENTS:
                self.__dict__[name] = fast.bind(name, self._params, functools.partial(self._call, name))
        self._ik_kernels = {
            elbow: fast.bind(f"ik_elbow_{elbow}", self._params, functools.partial(self._ik_validated, elbow))
            if fast is not None
            else functools.partial(self._ik_validated, elbow)
            for elbow in ELBOWS
        }

    # ----------------------------------------------------------------- parameters
    @property
    def params(self) -> np.ndarray:
        """The parameter vector in the generated functions' order (``backends.PARAM_NAMES``), read-only."""
        return self._params

    def parameters(self) -> dict[str, float]:
        """The physical parameters by name (SI units)."""
        return dict(self._values)

    def __getattr__(self, name: str) -> float:
        values = self.__dict__.get("_values")
        if values is not None and name in values:
            return float(values[name])
        raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")

    def __reduce__(self) -> tuple[type, tuple[float, ...]]:
        return (TwoR, tuple(self._values[k] for k in ("l1", "l2", "m1", "m2", "lc1", "lc2", "I1", "I2", "g")))

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v!r}" for k, v in self._values.items())
        return f"TwoR({inner})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, TwoR) and self._values == other._values

    def __hash__(self) -> int:
        return hash(tuple(self._values.items()))

    @property
    def compiled(self) -> bool:
        """Whether the compiled extension (the generated C) evaluates this arm; else the NumPy path does."""
        return self._compiled

    @property
    def reach(self) -> tuple[float, float]:
        """The reachable annulus ``(|l1 - l2|, l1 + l2)`` of end-effector distances from the base, m."""
        l1, l2 = self._values["l1"], self._values["l2"]
        return abs(l1 - l2), l1 + l2

    # ----------------------------------------------------------------- evaluation
    def _call(self, name: str, *values: Any) -> np.ndarray:
        """The validated path: check every input, broadcast, then evaluate (compiled when available)."""
        arrays = [(n, as_array(n, v, 2)) for n, v in zip(STATE_ARGUMENTS[name], values)]
        shape = batch_shape(arrays)
        out: Any = NotImplemented
        if self._compiled:
            packed = [np.ascontiguousarray(np.broadcast_to(a, (*shape, 2))) for _, a in arrays]
            out = getattr(self._fast, name)(*packed, self._params)
        if out is NotImplemented:
            out = getattr(self._numpy, name)(*(a for _, a in arrays), self._params)
        return out[()] if np.ndim(out) == 0 and isinstance(out, np.ndarray) else out

    def fk(self, q: Any) -> np.ndarray:
        """End-effector position ``p = (x, y)``, m, shape (..., 2), for joint angles ``q`` (..., 2), rad."""
        return self._call("fk", q)

    def pose(self, q: Any) -> np.ndarray:
        """End-effector pose ``T_0^2`` (the paper's equation (3)), shape (..., 4, 4)."""
        return self._call("pose", q)

    def link_poses(self, q: Any) -> np.ndarray:
        """``T_0^1`` and ``T_0^2`` stacked, shape (..., 2, 4, 4)."""
        return self._call("link_poses", q)

    def end_effector_angle(self, q: Any) -> np.ndarray:
        """Orientation of the end-effector frame about z, ``phi = theta1 + theta2`` (not wrapped), rad, shape (...)."""
        return self._call("end_effector_angle", q)

    def jacobian(self, q: Any) -> np.ndarray:
        """End-effector Jacobian ``dp/dq``, shape (..., 2, 2), m/rad."""
        return self._call("jacobian", q)

    def com_positions(self, q: Any) -> np.ndarray:
        """Centres of mass in the base frame, shape (..., 2, 2): (link, xy), m."""
        return self._call("com_positions", q)

    def com_velocities(self, q: Any, dq: Any) -> np.ndarray:
        """Velocities of the centres of mass, shape (..., 2, 2): (link, xy), m/s."""
        return self._call("com_velocities", q, dq)

    def mass_matrix(self, q: Any) -> np.ndarray:
        """Joint-space mass matrix ``M(q)``, shape (..., 2, 2), kg m^2."""
        return self._call("mass_matrix", q)

    def coriolis(self, q: Any, dq: Any) -> np.ndarray:
        """Coriolis matrix ``C(q, dq)`` (Christoffel symbols), shape (..., 2, 2): ``tau = M ddq + C dq + G``."""
        return self._call("coriolis", q, dq)

    def gravity(self, q: Any) -> np.ndarray:
        """Gravity torques ``G(q)``, shape (..., 2), N m."""
        return self._call("gravity", q)

    def inverse_dynamics(self, q: Any, dq: Any, ddq: Any) -> np.ndarray:
        """Joint torques ``tau`` (..., 2), N m, from the Euler-Lagrange equations (the paper's (28)-(29))."""
        return self._call("inverse_dynamics", q, dq, ddq)

    def forward_dynamics(self, q: Any, dq: Any, tau: Any) -> np.ndarray:
        """Joint accelerations ``ddq = M^-1 (tau - C dq - G)``, shape (..., 2), rad/s^2."""
        return self._call("forward_dynamics", q, dq, tau)

    def kinetic_energy(self, q: Any, dq: Any) -> np.ndarray:
        """Total kinetic energy ``K``, J, shape (...)."""
        return self._call("kinetic_energy", q, dq)

    def potential_energy(self, q: Any) -> np.ndarray:
        """Total potential energy ``V = sum m_i g y_ci`` (zero at y = 0), J, shape (...)."""
        return self._call("potential_energy", q)

    # ----------------------------------------------------------------- inverse kinematics
    def reachable(self, p: Any) -> np.ndarray:
        """Whether each target ``p`` (..., 2) lies in the reachable annulus (within 1e-12 (l1 + l2) of it)."""
        target = as_array("p", p, 2)
        margin = self._fast.reach_margin(np.ascontiguousarray(target), self._params)
        if margin is NotImplemented:
            margin = self._numpy.reach_margin(target, self._params)
        return np.asarray(margin) >= 0.0

    def ik(self, p: Any, elbow: str = "up") -> np.ndarray:
        """Joint angles reaching the target ``p = (x, y)`` (..., 2), m; returns ``q`` (..., 2), rad, in (-pi, pi].

        ``elbow`` is "up" (theta2 <= 0) or "down" (theta2 >= 0), the paper's names. A target on a reach
        boundary (the home position (2, 0) of the paper's arm) solves exactly. Any unreachable target in the
        batch raises ``UnreachableTargetError`` naming it; use ``ik_with_mask`` to get NaN rows and a mask
        instead.
        """
        kernel = self._ik_kernels.get(elbow) if isinstance(elbow, str) else None
        if kernel is None:
            raise ValueError(f"unknown elbow {elbow!r}; allowed: 'up' (theta2 <= 0) or 'down' (theta2 >= 0)")
        return kernel(p)

    def _ik_validated(self, elbow: str, p: Any) -> np.ndarray:
        """``ik`` on the validated path: raises ``UnreachableTargetError`` naming the first unreachable target."""
        q, ok = self.ik_with_mask(p, elbow)
        if not ok.all():
            target = as_array("p", p, 2)
            bad = tuple(int(i) for i in np.argwhere(~ok)[0]) if ok.ndim else ()
            x, y = (float(v) for v in target[bad])
            lo, hi = self.reach
            count = int(np.size(ok) - np.count_nonzero(ok))
            prefix = f"{count} of {ok.size} targets are out of reach; the first, at index {bad}: " if ok.ndim else ""
            raise UnreachableTargetError(
                f"{prefix}target ({x:.6g}, {y:.6g}) is out of reach: distance {np.hypot(x, y):.6g} m, "
                f"reachable {lo:.6g} m <= r <= {hi:.6g} m (|l1 - l2| to l1 + l2)"
            )
        return q

    def ik_with_mask(self, p: Any, elbow: str = "up") -> tuple[np.ndarray, np.ndarray]:
        """Like ``ik``, but unreachable targets give NaN rows: returns ``(q, reachable)``, shapes (..., 2), (...)."""
        if not isinstance(elbow, str) or elbow not in ELBOWS:
            raise ValueError(f"unknown elbow {elbow!r}; allowed: 'up' (theta2 <= 0) or 'down' (theta2 >= 0)")
        target = as_array("p", p, 2)
        ok = self.reachable(target)
        name = f"ik_elbow_{elbow}"
        q = getattr(self._fast, name)(np.ascontiguousarray(target), self._params)
        if q is NotImplemented:
            q = getattr(self._numpy, name)(target, self._params)
        q[~ok] = np.nan
        return q, ok

    # ----------------------------------------------------------------- simulation
    def simulate(self, *args: Any, **kwargs: Any) -> Any:
        """Integrate the forward dynamics; see ``twor_sym.simulate.simulate`` for the arguments."""
        from twor_sym.simulate import simulate

        return simulate(self, *args, **kwargs)
