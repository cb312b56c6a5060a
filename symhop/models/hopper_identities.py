"""The paper's printed identities on the hopper, as data for the exact audit.

:func:`identity_problem` is what :mod:`certify.identities` decides: the claims of
:mod:`symhop.models.hopper_printed` in every setting of :mod:`symhop.models.hopper_settings`
(one contact mode and one branch of ``psi`` of the literal paper law: the law, its
closed-loop flow and the region in which a claim is decided).
"""

from __future__ import annotations

from functools import lru_cache

from ..hopper.model import HopperModel, all_contacts
from .hopper_printed import PAPER_CLAIMS
from .hopper_settings import Branch, Setting, branches, make_setting, variables
from .identities import IdentityProblem


@lru_cache(maxsize=8)
def identity_problem(kinematics: str = "small", psi: str = "sign") -> IdentityProblem:
    """The paper's printed identities (:data:`~symhop.models.hopper_printed.PAPER_CLAIMS`)
    in all 16 contact modes and every branch of ``psi`` of the literal paper law, with
    the hopper's ``kinematics``."""
    model = HopperModel(kinematics)
    cells = [(c, b) for c in all_contacts() for b in branches(psi)]

    @lru_cache(maxsize=1)
    def settings() -> tuple[Setting, ...]:
        return tuple(make_setting(model, c, b) for c, b in cells)

    return IdentityProblem(
        variables(model), PAPER_CLAIMS, settings,
        options=(("kinematics", kinematics), ("psi", psi)),
        title="Symbolic audit of the paper's identities",
        subject="literal paper controller (eqs 12, 21, 32)",
        columns="mode label (paper's 1-8; 9-16 unnamed)")


__all__ = ["Branch", "Setting", "branches", "identity_problem", "make_setting", "variables"]
