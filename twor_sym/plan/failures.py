"""What a solve of ``twor_sym.plan`` that did not succeed raises: the options IPOPT refused, or its failure."""

from __future__ import annotations

import re
from typing import Any, NoReturn

from twor_sym.errors import ConvergenceError, InvalidArgumentError


def raise_failed_solve(exc: RuntimeError, opti: Any, objective: str, total: Any, ipopt_options: Any) -> NoReturn:
    """Raise the error of a solve that did not succeed.

    ``ValueError`` when IPOPT refused its options, else ``ConvergenceError`` with IPOPT's status, its iterations
    and the cost of the best point it reached.
    """
    try:
        stats = opti.stats()
    except RuntimeError:  # IPOPT never started: CasADi refused an option (unknown name or wrong type)
        found = re.search(r"(Unknown|No such IPOPT|Invalid) options?[^\n]*", str(exc))
        reason = found.group(0) if found else str(exc)
        raise InvalidArgumentError(f"ipopt_options={ipopt_options!r} is not accepted by IPOPT: {reason}") from None
    status = stats.get("return_status")
    if status == "Invalid_Option":
        raise InvalidArgumentError(
            f"ipopt_options={ipopt_options!r} is not accepted by IPOPT (status Invalid_Option: a value out of its "
            "range, or a linear solver this build does not have; IPOPT's list of options names the allowed values)"
        ) from None
    iterations = stats.get("iter_count")
    done = f"after {iterations} iterations" if isinstance(iterations, int) and iterations >= 0 else "at its start"
    best = float(opti.debug.value(total))
    raise ConvergenceError(
        f"IPOPT did not converge ({status}) for {objective} {done}; best point: cost {best:.6g}"
    ) from None
