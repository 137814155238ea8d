"""SymPy code printers for the three generated backends: NumPy, CasADi (Python) and C99.

Code is emitted through these printers and ``sympy.cse``, never by editing printed text.
"""

from __future__ import annotations

from typing import Any

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter


def _small_integer_power(expr: sp.Pow) -> int | None:
    exp = expr.exp
    if exp.is_Integer and 2 <= abs(int(exp)) <= 4:
        return int(exp)
    return None


def _fold(printer: Any, expr: sp.Basic, name: str) -> str:
    """``Max``/``Min`` of several arguments as nested two-argument calls ``name(name(a, b), c)``."""
    args = [printer._print(a) for a in expr.args]
    out = args[0]
    for a in args[1:]:
        out = f"{name}({out}, {a})"
    return out


class NumpyPrinter(NumPyPrinter):
    """NumPy printer that writes ``np.sin`` (the module imported as ``np``) and broadcasts ``Max``."""

    def __init__(self, settings: dict[str, Any] | None = None) -> None:
        super().__init__({"fully_qualified_modules": True, **(settings or {})})

    def _module_format(self, fqn: str, register: bool = True) -> str:  # noqa: D102
        name = super()._module_format(fqn, register)
        return "np." + name[len("numpy.") :] if name.startswith("numpy.") else name

    def _print_Max(self, expr: sp.Max) -> str:
        return _fold(self, expr, "np.maximum")

    def _print_Min(self, expr: sp.Min) -> str:
        return _fold(self, expr, "np.minimum")

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        k = _small_integer_power(expr)
        if k is not None and k < 0:
            return f"1/{self.parenthesize(expr.base, 100)}**{-k}"
        return str(super()._print_Pow(expr, rational=rational))


class CasadiPrinter(PythonCodePrinter):
    """Python printer for CasADi symbolic expressions: ``ca.sin``, ``ca.atan2``, ``ca.fmax``."""

    _FUNCTIONS = {
        "sin": "ca.sin",
        "cos": "ca.cos",
        "tan": "ca.tan",
        "atan2": "ca.atan2",
        "sqrt": "ca.sqrt",
        "exp": "ca.exp",
        "log": "ca.log",
        "Abs": "ca.fabs",
        "sign": "ca.sign",
    }

    def _print_Function(self, expr: sp.Function) -> str:
        name = type(expr).__name__
        if name not in self._FUNCTIONS:
            raise NotImplementedError(f"no CasADi translation for {name}")
        return f"{self._FUNCTIONS[name]}({', '.join(self._print(a) for a in expr.args)})"

    _print_sin = _print_cos = _print_tan = _print_atan2 = _print_exp = _print_log = _print_sign = _print_Function

    def _print_Abs(self, expr: sp.Abs) -> str:
        return f"ca.fabs({self._print(expr.args[0])})"

    def _print_Max(self, expr: sp.Max) -> str:
        return _fold(self, expr, "ca.fmax")

    def _print_Min(self, expr: sp.Min) -> str:
        return _fold(self, expr, "ca.fmin")

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        if expr.exp == sp.S.Half:
            return f"ca.sqrt({self._print(expr.base)})"
        k = _small_integer_power(expr)
        if k is not None and k < 0:
            return f"1/{self.parenthesize(expr.base, 100)}**{-k}"
        return str(super()._print_Pow(expr, rational=rational))


class CPrinter(C99CodePrinter):
    """C99 printer that writes small integer powers as products and ``Max`` as ``fmax``."""

    def _print_Pow(self, expr: sp.Pow) -> str:
        k = _small_integer_power(expr)
        if k is None:
            return str(super()._print_Pow(expr))
        base = self.parenthesize(expr.base, 100)
        prod = "*".join([base] * abs(k))
        return f"1.0/({prod})" if k < 0 else f"({prod})"

    def _print_Max(self, expr: sp.Max) -> str:
        return _fold(self, expr, "fmax")

    def _print_Min(self, expr: sp.Min) -> str:
        return _fold(self, expr, "fmin")
