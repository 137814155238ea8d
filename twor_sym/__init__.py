"""twor-sym: kinematics and dynamics of the planar 2-R arm, generated from a SymPy derivation.

The derivation (``derive/``) is emitted as NumPy, CasADi and C functions; this package evaluates them.

>>> from twor_sym import TwoR
>>> arm = TwoR()                                  # the paper's arm
>>> arm.ik([0.86, 1.5], elbow="down").round(4).tolist()
[0.5236, 1.0532]
"""

from twor_sym.arm import ELBOWS, TwoR
from twor_sym.backends import DEFAULT_PARAMS, PARAM_NAMES, casadi_function
from twor_sym.errors import (
    InputShapeError,
    InvalidModelError,
    NonFiniteInputError,
    TworSymError,
    UnreachableTargetError,
)
from twor_sym.export import export_mjcf, export_urdf
from twor_sym.simulate import Trajectory, simulate

__all__ = [
    "DEFAULT_PARAMS",
    "ELBOWS",
    "PARAM_NAMES",
    "InputShapeError",
    "InvalidModelError",
    "NonFiniteInputError",
    "Trajectory",
    "TwoR",
    "TworSymError",
    "UnreachableTargetError",
    "casadi_function",
    "export_mjcf",
    "export_urdf",
    "simulate",
]
__version__ = "0.1.0"
