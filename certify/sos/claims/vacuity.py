"""Vacuous claims, and the human-readable verdict texts (one copy, for writer and verifier).

A proven identity can still say nothing.  ``V_m(x) >= 0`` and ``d/dt V_m <= 0`` hold for
``V_m = 0``; any claim holds on an empty set (a domain ``{-1 >= 0}``, a sublevel set
``{V <= level}`` below ``min V``, a ball ``B`` outside the domain).  Such a claim is
*vacuous*: reported as such, never counted as certified.  Two exact tests:

* the function is **constant** in the mode (for ``positivity`` and ``decrease``; for a
  ``jump``, constant on both sides of the guard);
* the claim's set (domain, constraints, ball, sublevel set, guard surface) has **no
  witness**: a certified claim on a set must come with a rational point of that set,
  checked exactly here (the certifier searches one; the verifier re-checks it).

The verdict texts are functions of the data, so the verifier regenerates them instead of
trusting what a file says.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Mapping, Sequence

from ..hybrid.system import PolySystem
from ..poly.polynomial import Poly
from .conditions import Condition, FunctionOf, factors

CERTIFIED = "exact identity and cone membership proven"
IDENTICALLY_ZERO = "the claimed nonnegative quantity is identically zero"


def claim_set(cond: Condition, system: PolySystem, fn: FunctionOf
              ) -> tuple[list[Poly], Poly | None]:
    """The set a condition speaks about: inequalities ``t_k >= 0`` and an equality ``g = 0``.

    Empty lists mean all of ``R^n`` (no witness needed).
    """
    ineqs, eq = [], None
    for f in factors(cond, system, fn):
        if f.kind == "free":
            eq = f.times
        else:
            ineqs.append(f.times)
    return ineqs, eq


def constant_reason(cond: Condition, system: PolySystem,
                    functions: Mapping[str, Mapping[str, Poly]]) -> str:
    """Why the claim is vacuous because its function is constant, or ``""``."""
    modes = cond.rule.constant_modes(cond, system)
    if not modes:
        return ""
    values = []
    for m in modes:
        p = functions.get(cond.function, {}).get(m)
        value = None if p is None else p.constant_value()
        if value is None:
            return ""
        values.append(f"{cond.function}_{m} = {value}")
    return ("vacuous: " + " and ".join(values) + " is constant, so the claim says nothing "
            "about the state")


def witness_reason(cond: Condition, system: PolySystem, fn: FunctionOf,
                   witness: Sequence[Fraction] | None) -> str:
    """``""`` if the claim's set is all of ``R^n`` or ``witness`` lies in it exactly."""
    ineqs, eq = claim_set(cond, system, fn)
    if not ineqs and eq is None:
        return ""
    if witness is None:
        return ("vacuous unless its set is non-empty, and no point of the set was found "
                "(the domain, constraints, ball or sublevel set may exclude each other)")
    if len(witness) != system.nx:
        return f"witness has {len(witness)} coordinates, expected {system.nx}"
    if eq is not None and eq.evaluate(witness) != 0:
        return "witness is not on the guard surface (g != 0)"
    for k, h in enumerate(ineqs):
        if h.evaluate(witness) < 0:
            return f"witness is outside the claim's set (set polynomial {k} is negative)"
    return ""


def _coords(names: Sequence[str], point: Sequence[Fraction]) -> str:
    return ", ".join(f"{n}={float(v):.6g}" for n, v in zip(names, point))


def refuted_reason(cond: Condition, counterexample: Mapping[str, object],
                   names: Sequence[str]) -> str:
    """The text of a refutation, from its counterexample alone."""
    point = [Fraction(str(v)) for v in counterexample["point"]]  # type: ignore[attr-defined]
    if counterexample["kind"] == "equilibrium":
        where = " and the ball B" if cond.ball is not None else ""
        return (f"equilibrium in the domain{where} at {_coords(names, point)}: the constant "
                "trajectory never leaves the mode")
    value = Fraction(str(counterexample["value"]))
    return (f"at {_coords(names, point)} (in the set) the claimed nonnegative quantity is "
            f"{float(value):.6g}")


def certified_reason(proof: Mapping[str, object]) -> str:
    sos = proof.get("sos")
    empty = proof.get("multipliers") == [] and isinstance(sos, dict) and sos.get("basis") == []
    return f"{CERTIFIED} ({IDENTICALLY_ZERO})" if empty else CERTIFIED
