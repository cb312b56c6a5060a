"""The decision of one claim in one setting, and the audit of every claim in every setting
of an :class:`~symhop.models.identities.IdentityProblem`."""

from __future__ import annotations

from collections.abc import Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any
from weakref import WeakKeyDictionary

import casadi as ca
import sympy

from symhop.models.identities import IdentityClaim as Claim
from symhop.models.identities import IdentityProblem, IdentitySetting, Variables
from symhop.verdict import Verdict

from ..symbolic import exact_rational
from .algebra import numerator, symbols, sympy_of
from .search import counterexample
from .signs import positive_in_params, ratio_sign

Setting = IdentitySetting


def _gens(v: Variables) -> frozenset[sympy.Symbol]:
    """The variables of a proof: states and inputs (every other symbol is a parameter)."""
    return frozenset(symbols(v.state_names)) | frozenset(symbols(v.input_names))


_KNOWN: WeakKeyDictionary[Any, list[tuple[sympy.Expr, int]]] = WeakKeyDictionary()


def known_signs(setting: Setting) -> list[tuple[sympy.Expr, int]]:
    """The first ``n_known`` region entries of ``setting`` (each ``>= 0``, sign ``+1``) in
    sympy, which sign proofs may use; translated once per setting."""
    if setting not in _KNOWN:
        n = setting.n_known
        region = sympy_of(setting.variables, ca.vertcat(*setting.region[:n])) if n else []
        _KNOWN[setting] = [(sympy.expand(region[i]), 1) for i in range(n)]
    return _KNOWN[setting]


@dataclass(frozen=True)
class ClaimResult:
    """The decision of one claim in one (mode, branch)."""

    claim: str
    mode: str
    label: int
    branch: str
    status: Verdict
    detail: str
    counterexample: dict[str, float] | None = None
    params: dict[str, float] | None = None
    residual: float | None = None
    condition: str = ""

    def as_dict(self) -> dict:
        return {"claim": self.claim, "mode": self.mode, "label": self.label,
                "branch": self.branch, "status": self.status.value, "detail": self.detail,
                "condition": self.condition, "counterexample": self.counterexample,
                "params": self.params, "residual": self.residual}


def _zero(exprs: sympy.Matrix) -> bool:
    return all(numerator(e)[0] == 0 for e in exprs)


def _decide_span(claim: Claim, setting: Setting, params: tuple[float, ...]
                 ) -> tuple[Verdict, str, dict[str, float] | None, dict[str, float] | None]:
    """A span claim: its matrix has full row rank, or a row vector orthogonal to every
    column (exact, at the parameter values ``params``)."""
    assert claim.span is not None
    a, names = claim.span(setting)
    rows = claim.span_rows
    rank = a.rank()
    if rank == len(rows):
        return (Verdict.HOLDS, f"rank {rank}: any ({', '.join(rows)}) is realised", None,
                None)
    null = (a.T.nullspace() if a.cols else [sympy.eye(len(rows))[:, 0]])[0]
    pnames = setting.variables.param_names
    used = {n: params[pnames.index(n)] for n in names}
    at = {sympy.Symbol(n): exact_rational(val, "decimal") for n, val in used.items()}
    w = {name: float(null[i].xreplace(at)) for i, name in enumerate(rows)}
    return (Verdict.FAILS, f"rank {rank} < {len(rows)}: target orthogonal to every "
            f"{claim.span_column}'s column", w, used)


def decide(claim: Claim, setting: Setting, params: Sequence[float] | None = None
           ) -> ClaimResult:
    """Decide ``claim`` in ``setting`` exactly (the order is in :mod:`certify.identities`);
    counterexamples are sought at the parameter values ``params`` (default: the
    variables' ``param_values``)."""
    v = setting.variables
    pv = v.param_values if params is None else tuple(float(x) for x in params)

    def out(status: Verdict, detail: str, **extra: Any) -> ClaimResult:
        return ClaimResult(claim.key, setting.mode_name, setting.mode_label,
                           setting.branch_name, status, detail, **extra)

    if claim.rank:
        status, detail, cex, used = _decide_span(claim, setting, pv)
        return out(status=status, detail=detail, counterexample=cex,
                   params=used if cex else None, residual=None)
    lhs, rhs = claim.build(setting)
    diff = lhs - rhs if claim.kind == "eq" else lhs
    # an exactly verified counterexample settles "fails" at once; the (slower) sympy
    # translation, identity test and sign proof run only when the search finds none
    search = counterexample(setting, diff, claim, pv)
    found = search.found
    pvals = dict(zip(v.param_names, pv))
    if found is None:
        proof = _prove(claim, setting, diff)
        if proof is not None:
            return out(status=proof[0], detail=proof[1])
    if claim.assume:
        assumed = counterexample(setting, diff, claim, pv, assume=True).found
        if assumed is not None:
            return out(status=Verdict.FAILS, counterexample=assumed[0],
                       detail=f"fails even if {claim.assumption}", params=pvals,
                       residual=assumed[1])
        zero = {sympy.Symbol(n): 0 for n in claim.assume}
        sub = sympy_of(v, diff).xreplace(zero)
        if _under_assumption(claim, sub, known_signs(setting), _gens(v), zero):
            return out(status=Verdict.HOLDS_IF, condition=claim.assumption,
                       detail=f"holds if {claim.assumption}"
                       + ("; fails without it" if found else ""),
                       counterexample=found[0] if found else None,
                       params=pvals if found else None,
                       residual=found[1] if found else None)
    if found is not None:
        detail = "nonzero residual" if claim.kind == "eq" else "positive at a state of the mode"
        return out(status=Verdict.FAILS, detail=detail, counterexample=found[0],
                   params=pvals, residual=found[1])
    what = "not an identity, but" if claim.kind == "eq" else "no sign proof, and"
    inside = search.inside
    where = (f"none of the {inside} sampled states in the mode's domain and branch violates "
             "it" if inside else "no sampled state lies in the mode's domain and branch (it "
             "may be empty or thin)")
    return out(status=Verdict.UNDECIDED, detail=f"{what} {where}")


def _prove(claim: Claim, setting: Setting, diff: ca.SX) -> tuple[Verdict, str] | None:
    """The exact proof attempt: vacuous branch, zero numerator (``==``), sign certificate
    (``<= 0``); ``None`` when nothing is proven."""
    gens = _gens(setting.variables)
    exact = sympy_of(setting.variables, diff)
    rest = {sympy.Symbol(n): 0 for n in claim.at_rest}
    exact = exact.xreplace(rest)
    known = [(sympy.expand(k.xreplace(rest)), sg) for k, sg in known_signs(setting)]
    for k, _ in known:
        if not (k.free_symbols & gens) and positive_in_params(k) == -1:
            return (Verdict.VACUOUS, f"vacuous: the branch needs {k} >= 0, which is false for "
                    "positive parameters (e.g. V_T >= width with the rates zero)")
    try:
        nums = [numerator(e)[0] for e in exact]
    except ValueError as err:
        return Verdict.OUTSIDE, f"not decidable exactly: {err}"
    if all(n == 0 for n in nums):
        return Verdict.HOLDS, ("<= 0: identically zero" if claim.kind == "le0" else
                               "identically zero (exact polynomial identity)")
    if claim.kind == "le0":
        sgn, info = ratio_sign(exact[0], nums[0], gens, known)
        if sgn < 0:
            return Verdict.HOLDS, "<= 0: " + info
    return None


def _under_assumption(claim: Claim, sub: sympy.Matrix, known: list[tuple[sympy.Expr, int]],
                      gens: AbstractSet[sympy.Symbol], zero: dict[sympy.Symbol, int]) -> bool:
    """Exact proof of the claim with the assumed states set to zero (``sub``)."""
    if claim.kind == "eq":
        return _zero(sub)
    alg = numerator(sub[0])[0]
    if alg == 0:
        return True
    known_sub = [(sympy.expand(k.xreplace(zero)), s) for k, s in known]
    sgn, _ = ratio_sign(sub[0], alg, gens, known_sub)
    return sgn < 0


# -- the audit ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Audit:
    """All verdicts of one audit run of ``problem``."""

    problem: IdentityProblem = field(compare=False, repr=False)
    claims: tuple[Claim, ...]
    verdicts: tuple[ClaimResult, ...] = field(default_factory=tuple)

    @property
    def options(self) -> dict[str, str]:
        """What the problem was built with (the hopper's: kinematics, psi)."""
        return dict(self.problem.options)

    def table(self) -> dict[tuple[str, str, str], ClaimResult]:
        return {(v.claim, v.mode, v.branch): v for v in self.verdicts}

    def as_dict(self) -> dict:
        return {**self.options,
                "parameters": "symbolic (holds = for every positive parameter value); "
                              "counterexamples at the default parameters",
                "claims": [{"key": c.key, "equation": c.equation, "printed": c.printed,
                            "reading": c.reading, "kind": c.kind,
                            "assumption": c.assumption} for c in self.claims],
                "verdicts": [v.as_dict() for v in self.verdicts]}


@lru_cache(maxsize=8)
def run_audit(problem: IdentityProblem, keys: tuple[str, ...] | None = None) -> Audit:
    """Decide every claim of ``problem`` (or those in ``keys``) in every setting."""
    claims = tuple(c for c in problem.claims if keys is None or c.key in keys)
    out = []
    made = problem.settings()
    cache: dict[tuple[str, str], ClaimResult] = {}
    for claim in claims:
        for setting in made:
            key = (claim.key, setting.mode_name)
            if not claim.uses_psi and key in cache and cache[key].status is Verdict.HOLDS:
                # an identity independent of the branch holds in every branch; a failure
                # is re-decided so that its counterexample lies in this branch
                out.append(replace(cache[key], branch=setting.branch_name))
                continue
            v = decide(claim, setting)
            cache[key] = v
            out.append(v)
    return Audit(problem, claims, tuple(out))
