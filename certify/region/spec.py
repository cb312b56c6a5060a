"""Data shared by the region problems: enclosure settings and a box's enclosures."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["Settings", "BoxImage", "BACKENDS"]

#: how validated Taylor steps are computed: python-flint arb balls replaying the CasADi
#: tapes, or the same CasADi graphs as outward-rounded interval C
#: (:mod:`certify.region.compiled`)
BACKENDS = ("arb", "compiled")


@dataclass(frozen=True)
class Settings:
    """Validated-integration settings: Taylor order, first step [s], per-step
    remainder target (chooses step lengths only; every remainder is enclosed), and the
    :data:`BACKENDS` entry that makes the Taylor steps."""

    order: int = 20
    h0: float = 0.1
    tol: float = 1e-16
    backend: str = "arb"

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise ValueError(f"the backend must be one of {', '.join(BACKENDS)}, got "
                             f"{self.backend!r}")

    def as_dict(self) -> dict[str, Any]:
        """The settings as a certificate's problem states them; a compiled backend adds
        the digest of its interval code (:func:`certify.region.compiled.code_digest`)."""
        out: dict[str, Any] = {"order": self.order, "h0": self.h0, "tol": self.tol}
        if self.backend != "arb":
            from .compiled.library import code_digest

            out |= {"backend": self.backend, "interval_code": code_digest()}
        return out


@dataclass(frozen=True)
class BoxImage:
    """Enclosures over one box of section coordinates."""

    image: tuple[Any, ...]  # P(box), section coordinates (arb)
    dp: Any  # arb_mat: DP on the box, section coordinates (None: a C^0 enclosure only)
    time: Any  # arb: return time
