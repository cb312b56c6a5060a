"""What a model offers the exact checks: its polynomial closed loop and the claims about it.

:class:`LyapunovClaims` is data: the closed loop (a :class:`~symhop.hybrid.HybridSystem`
whose modes, guards and resets are polynomial), the functions the claims are about (one
CasADi ``f(x, p)`` per function and mode), which claims are made (positivity, decrease,
non-increase across every guard; for a model that offers them, "the mode is left" on a
bounded set and the constraint bounds on a sublevel set), where counterexamples are
searched, and how a certificate names the model (its ``origin``, from which
:func:`symhop.models.lyapunov.claims_from_origin` builds the same claims again).  The checks
(:mod:`certify.sos.models`) read nothing else of a model, so a user's model and the
hopper take one path.

:func:`symhop.models.lyapunov.lyapunov_claims` gives a model's claims: a model may supply
its own (the hopper: :mod:`.hopper_claims`, the paper's ``V1``, ``V2`` or a law's own
functions); any other polynomial model offers its mode energies (:func:`energy_claims`).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from ..hybrid import HybridSystem
from .spec import ModelError, ModelSpec

#: the function name of the mode energies (:func:`energy_claims`)
ENERGY = "E"


@dataclass(frozen=True)
class ExitSet:
    """The bounded set ``B`` of a "mode left" claim, ``sum ((x - center) / scale)^2 <= 1``,
    and the rate ``eps`` [1/s] at which the exit function must fall there."""

    center: tuple[Fraction, ...]
    scale: tuple[Fraction, ...]
    eps: Fraction


@dataclass(frozen=True)
class LyapunovClaims:
    """The claims about one model (module docstring).

    Parameters
    ----------
    system : HybridSystem
        The closed loop; its ``params`` are the values the claims are about.
    functions : tuple of (name, ((mode, casadi.Function), ...))
        Per function, per mode, ``f(x, p)``, in the order the claims list them.
    origin : tuple of (key, value)
        How a certificate names the model (JSON values); :func:`claims_from_origin`
        reads it back.
    positivity_on_domain : bool
        ``f >= 0`` on the mode's domain (``True``) or everywhere (``False``).
    decrease_valid : bool
        The decrease claims assume the mode's constraints too (where the model is valid).
    exit_set : ExitSet or None
        With one, each mode gets a "mode left" claim on its domain, constraints and ``B``.
    sublevel, level : str, Fraction or None
        With a level, each constraint whose name starts with one of ``bound_prefixes`` is
        claimed ``>= 0`` on the domain and ``{sublevel <= level}`` (the default level).
    box : tuple of (low, high) or None
        Where counterexamples and witnesses are searched (``None``: from the sets).
    not_polynomial : str
        Why the closed loop cannot be certified ("" if it can), said before any work.
    hint : str
        Added to the message when a part of the closed loop is not polynomial.
    """

    system: HybridSystem
    functions: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]
    origin: tuple[tuple[str, Any], ...]
    positivity_on_domain: bool = True
    decrease_valid: bool = False
    exit_set: ExitSet | None = None
    sublevel: str = ""
    level: Fraction | None = None
    bound_prefixes: tuple[str, ...] = ()
    box: tuple[tuple[float, float], ...] | None = None
    not_polynomial: str = ""
    hint: str = ""


def energy_claims(spec: ModelSpec) -> LyapunovClaims:
    """The energy claims of a polynomial model: ``E_m >= 0`` on each domain, ``dE_m/dt <=
    0`` there, ``E`` never grows across a reset (``E_m``: the mode's :attr:`Mode.energy`)."""
    if not spec.polynomial:
        raise ModelError(f"model {spec.name!r} is not polynomial (its spec says so): "
                         "symhop certify reads polynomial closed loops only")
    missing = [m.name for m in spec.system.modes if m.energy is None]
    if missing:
        raise ModelError(f"model {spec.name!r} has no energy in modes {missing}: the zoo "
                         "certificate is about the mode energies")
    source = spec.source
    origin = (("model", spec.name), ("target", source.target if source else spec.name),
              ("options", {k: v for k, v in (source.options if source else ())}),
              ("params", {n: repr(float(v)) for n, v in zip(spec.system.param_names,
                                                          spec.system.params)}))
    return LyapunovClaims(spec.system, ((ENERGY, tuple((m.name, m.energy)
                                                       for m in spec.system.modes)),),
                          origin)


__all__ = ["ENERGY", "ExitSet", "LyapunovClaims", "energy_claims"]
