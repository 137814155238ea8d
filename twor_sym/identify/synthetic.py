"""Synthetic measurements: an arm with known parameters moved along a trajectory, measured as a real arm is.

The torques are the arm's inverse dynamics along the trajectory (the torques that produce exactly that motion)
plus its joints' drives when ``drives`` gives them (per joint ``(Ia, Fv, Fc)``: ``Ia ddq + Fv dq + Fc sign(dq)``),
with Gaussian noise of ``torque_noise`` times each joint's RMS torque added; the joint positions are rounded to
an encoder of ``encoder_counts`` counts per revolution (revolute) or to ``linear_resolution`` (prismatic). The
velocities and accelerations are not given: the estimate has to differentiate the quantised positions, as on a
real arm.
"""

from __future__ import annotations

import numpy as np

from twor_sym._validate import positive_number
from twor_sym.arm import SerialArm
from twor_sym.errors import InvalidArgumentError
from twor_sym.identify.data import Measurements
from twor_sym.identify.excitation import FourierTrajectory


def synthetic_measurements(
    arm: SerialArm,
    trajectory: FourierTrajectory,
    *,
    duration: float,
    rate: float = 200.0,
    torque_noise: float = 0.01,
    encoder_counts: int = 2**18,
    linear_resolution: float = 1e-6,
    drives: np.ndarray | None = None,
    seed: int = 0,
) -> Measurements:
    """Samples of ``trajectory`` at ``rate`` (Hz) for ``duration`` (s), torques from ``arm`` (see the module doc)."""
    duration, rate = positive_number("duration", duration), positive_number("rate", rate)
    count = int(round(duration * rate))
    if not 10 <= count <= 5_000_000:
        raise InvalidArgumentError(f"duration * rate gives {count} samples; allowed 10 to 5,000,000")
    if torque_noise < 0 or not np.isfinite(torque_noise):
        raise InvalidArgumentError(f"torque_noise must be a finite fraction >= 0, got {torque_noise}")
    rng = np.random.default_rng(seed)
    t = np.arange(count) / rate
    q, dq, ddq = trajectory(t)
    tau = arm.inverse_dynamics(q, dq, ddq)
    if drives is not None:
        drives = np.asarray(drives, dtype=float)
        if drives.shape != (arm.n, 3) or not np.isfinite(drives).all():
            raise InvalidArgumentError(f"drives must be finite, shape ({arm.n}, 3): (Ia, Fv, Fc) per joint")
        tau = tau + drives[:, 0] * ddq + drives[:, 1] * dq + drives[:, 2] * np.sign(dq)
    rms = np.sqrt(np.mean(tau**2, axis=0))
    noisy = tau + torque_noise * rms * rng.standard_normal(tau.shape)
    step = np.where(np.array(arm.joint_types) == "revolute", 2 * np.pi / encoder_counts, linear_resolution)
    return Measurements(t, np.round(q / step) * step, noisy)
