"""SOS / SDSOS / DSOS certificates for multiple Lyapunov functions on hybrid systems.

Build (:mod:`.claims`, :mod:`.solve`), solve (Clarabel, SCS), round and prove in exact
rational arithmetic (:mod:`.exact`), search counterexamples and witnesses
(:mod:`.search`), decide many claims (:mod:`.decide`), keep verdicts across runs
(:mod:`.cache`), write a JSON certificate and re-check it from the file alone
(:mod:`.files`).  The data they share: exact polynomials (:mod:`.poly`) and the
polynomial hybrid system (:mod:`.hybrid`); what is claimed about a model:
:mod:`.models`.

The names below are imported when first used, so importing the package (or one of its
parts, such as the verifier) does not load the solvers.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names for type checkers; at run time they come from __getattr__
    from .claims.conditions import KINDS, Ball, Condition
    from .decide.run import ConditionResult, Run, Template, certify, decide_conditions
    from .exact.gram import CONES, in_cone, ldl_psd
    from .files.certificate import read_certificate, write_certificate
    from .files.verify import Verification, verify_data, verify_file
    from .hybrid.system import PolyGuard, PolyMode, PolySystem, from_hybrid
    from .poly.polynomial import Poly, to_fraction
    from .solve.program import SOSProgram

#: public name -> the module that defines it
_WHERE: dict[str, str] = {
    "read_certificate": ".files.certificate", "write_certificate": ".files.certificate",
    "KINDS": ".claims.conditions", "Ball": ".claims.conditions",
    "Condition": ".claims.conditions",
    "CONES": ".exact.gram", "in_cone": ".exact.gram", "ldl_psd": ".exact.gram",
    "Poly": ".poly.polynomial", "to_fraction": ".poly.polynomial",
    "SOSProgram": ".solve.program",
    "ConditionResult": ".decide.run", "Run": ".decide.run", "Template": ".decide.run",
    "certify": ".decide.run", "decide_conditions": ".decide.run",
    "PolyGuard": ".hybrid.system", "PolyMode": ".hybrid.system",
    "PolySystem": ".hybrid.system", "from_hybrid": ".hybrid.system",
    "Verification": ".files.verify", "verify_data": ".files.verify",
    "verify_file": ".files.verify",
}


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(_WHERE[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_WHERE])


__all__ = [
    "Ball", "CONES", "Condition", "ConditionResult", "KINDS", "Poly", "PolyGuard", "PolyMode",
    "PolySystem", "Run", "SOSProgram", "Template", "Verification", "certify", "decide_conditions",
    "from_hybrid", "in_cone", "ldl_psd", "read_certificate", "to_fraction", "verify_data",
    "verify_file", "write_certificate",
]
