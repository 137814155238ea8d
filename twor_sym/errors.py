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


class InvalidArgumentError(TworSymError):
    """An argument's value is outside what the function accepts; the message names it and the allowed range."""


class InvalidTypeError(TworSymError, TypeError):
    """An argument has the wrong type (also a ``TypeError``); the message names it and the allowed types."""


class BudgetExceededError(TworSymError):
    """A computation would exceed its budget (steps, samples, memory, seconds); names the limit and how to raise it."""


class GeneratedCodeError(TworSymError):
    """A generated directory's files are missing, corrupted, or not the ones its manifest records."""


class InternalError(RuntimeError):
    """A failure of twor-sym itself (a bug, or a tool it runs failing), not of the user's input."""
