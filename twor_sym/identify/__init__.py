"""Identification: an arm's inertial parameters from its measured motion.

``arm.regressor`` and ``arm.base_regressor`` (generated for every arm) give ``tau = Y pi``; this package adds
exciting trajectories (``optimise_excitation``), the measured-data format (``read_csv``), the estimates
(``least_squares``, ``weighted_least_squares``, ``physically_consistent``), the whole pipeline (``identify``,
``write_identification``) and the synthetic benchmark (``synthetic_benchmark``). It needs the ``identify``
extra (SciPy and cvxpy with Clarabel): ``pip install 'twor-sym[identify]'``.
"""

from twor_sym.identify.benchmark import BenchmarkResult, synthetic_benchmark
from twor_sym.identify.data import Measurements, read_csv, with_derivatives, write_csv
from twor_sym.identify.estimate import Estimate, least_squares, physically_consistent, weighted_least_squares
from twor_sym.identify.excitation import ExcitationResult, FourierTrajectory, optimise_excitation
from twor_sym.identify.model import IdentifiedArm
from twor_sym.identify.run import Fit, Identification, identify, write_identification
from twor_sym.identify.synthetic import synthetic_measurements

__all__ = [
    "BenchmarkResult",
    "Estimate",
    "ExcitationResult",
    "Fit",
    "FourierTrajectory",
    "IdentifiedArm",
    "Identification",
    "Measurements",
    "identify",
    "least_squares",
    "optimise_excitation",
    "physically_consistent",
    "read_csv",
    "synthetic_benchmark",
    "synthetic_measurements",
    "weighted_least_squares",
    "with_derivatives",
    "write_csv",
    "write_identification",
]
