"""Errors raised by twor-sym.

Each is a ``ValueError`` whose message names the problem and the allowed range; a wrong type is a ``TypeError``.
"""

from __future__ import annotations


class TworSymError(ValueError):
    """Base class of twor-sym's value errors."""


class InvalidModelError(TworSymError):
    """A physical parameter is outside its allowed range (a non-positive length or mass, a negative inertia)."""


class InputShapeError(TworSymError):
    """An input array has the wrong shape, or inputs whose batch shapes do not broadcast."""


class NonFiniteInputError(TworSymError):
    """An input holds NaN or infinity."""


class UnreachableTargetError(TworSymError):
    """An inverse-kinematics target lies outside the arm's reachable annulus."""


class ConvergenceError(TworSymError):
    """An iterative solver (numerical inverse kinematics) did not reach its tolerance; names the best it reached."""
