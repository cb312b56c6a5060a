"""What a model supplies for an exact audit of printed identities (data for the checks).

An :class:`IdentityProblem` is a list of claims (:class:`IdentityClaim`: ``lhs == rhs``
or ``lhs <= 0``, built from CasADi expressions) and the settings they are decided in
(any object with the attributes of :class:`IdentitySetting`: a contact mode and a branch
of a piecewise law, with the region, each ``>= 0``, in which the claim is decided), over
the symbols of :class:`Variables`.  :mod:`certify.identities` decides each claim in each
setting; the hopper supplies the paper's printed identities
(:mod:`symhop.models.hopper_identities`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Protocol, Sequence

import numpy as np


@dataclass(frozen=True, eq=False)
class Variables:
    """The symbols an audit decides over: states ``x``, inputs ``u`` and parameters ``p``
    (CasADi column symbols, named by ``*_names``), the default parameter values (where
    counterexamples are sought), the candidate states of the counterexample search and
    how plausible each one is.

    ``samples(n, values, seed)``: ``n`` candidate points as columns (rows: the states,
    then the inputs) for the parameter values ``values``; ``cost(points, values)``: one
    number per column, the lower the more plausible (tried first)."""

    x: Any
    u: Any
    p: Any
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    param_names: tuple[str, ...]
    param_values: tuple[float, ...]
    samples: Callable[[int, tuple[float, ...], int], np.ndarray]
    cost: Callable[[np.ndarray, tuple[float, ...]], np.ndarray]


class IdentitySetting(Protocol):
    """What the audit reads of a setting (a model's own setting type carries more, for
    its claims' builders)."""

    @property
    def variables(self) -> Variables: ...

    @property
    def mode_name(self) -> str: ...

    @property
    def mode_label(self) -> int: ...

    @property
    def branch_name(self) -> str: ...

    @property
    def region(self) -> tuple[Any, ...]: ...  # each entry ``>= 0``

    @property
    def n_known(self) -> int: ...  # the first entries of ``region`` proofs may use


#: ``(lhs, rhs)`` of a claim in one setting (CasADi, in the variables' ``x, u, p``)
Builder = Callable[[Any], tuple[Any, Any]]
#: the matrix of a span claim in one setting (sympy, one column per active contact) and
#: the names of the parameters its free symbols are (in the order a counterexample lists
#: their values)
Span = Callable[[Any], Any]


@dataclass(frozen=True)
class IdentityClaim:
    """A printed identity: ``lhs == rhs`` (``kind="eq"``) or ``lhs <= 0`` (``"le0"``).

    ``open_loop``: the inputs are free (else they are 0 in the search: the closed loop
    substitutes its law); ``uses_psi``: its truth may differ between the branches of a
    setting's law (else a proof in one branch holds in all of them); ``assume``: states
    set to 0 by the printed assumption ``assumption``; ``at_rest``: states the statement
    itself sets to 0.  ``span``: a claim about a matrix instead of ``(lhs, rhs)``: its
    columns (one per ``span_column`` in the setting) span the space of its rows
    ``span_rows``."""

    key: str
    equation: str
    printed: str
    reading: str
    kind: str
    build: Builder
    open_loop: bool = False
    uses_psi: bool = True
    assume: tuple[str, ...] = ()
    assumption: str = ""
    span: Span | None = None
    span_rows: tuple[str, ...] = ()
    span_column: str = "contact"
    at_rest: tuple[str, ...] = ()

    @property
    def rank(self) -> bool:
        """A span claim (decided by the rank of its matrix)."""
        return self.span is not None


@dataclass(frozen=True, eq=False)
class IdentityProblem:
    """The claims of one audit and the settings (in table order) they are decided in.

    ``options``: what the audit was built with (the hopper: kinematics, psi), first in
    its JSON; ``title``, ``subject``, ``columns``: the text table's heading, what the
    settings are of, and what its columns are."""

    variables: Variables
    claims: tuple[IdentityClaim, ...]
    settings: Callable[[], Sequence[Any]]
    options: tuple[tuple[str, str], ...] = ()
    title: str = "Symbolic audit of the printed identities"
    subject: str = ""
    columns: str = "mode label"


__all__ = ["Builder", "IdentityClaim", "IdentityProblem", "IdentitySetting", "Span",
           "Variables"]
