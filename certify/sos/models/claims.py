"""The claims about a model, decided: one path for every model with a polynomial closed loop.

What is claimed comes from the model (:func:`symhop.models.claims.lyapunov_claims`: the
closed loop, the functions per mode, which claims, where to search, how a certificate
names the model); nothing here knows which model it is.  Per mode (and per guard):

* ``positivity`` and ``decrease`` of each function (on the domain, or globally; the
  decrease on the domain and, if the model asks, its constraints);
* ``jump``: non-increase across every guard out of the mode;
* ``leave`` (if the model gives a bounded set ``B``): a searched quadratic ``W`` with
  ``Wdot <= -eps`` on ``D_m cap B``, refuted by an equilibrium there;
* ``bound`` (if the model gives a sublevel function and level): each named constraint on
  ``D_m cap {V <= level}``, solved only where that ``V``'s decrease is certified (the
  sublevel set is then invariant); elsewhere only a counterexample is sought.

The certificate's ``origin`` is the model's own naming plus the run's settings (modes,
cone, level, the template of ``W``) and the code version; :func:`regenerate` builds the
same system, functions and claims again from it alone.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

import numpy as np

from ..claims.conditions import Ball, Condition
from ..decide.run import Run, Template, decide_conditions
from ..hybrid.system import PolySystem, from_hybrid, poly_of_casadi
from ..poly.polynomial import Poly, to_fraction

if TYPE_CHECKING:
    from symhop.models.claims import LyapunovClaims

    from ..cache.store import ClaimCache
    from ..decide.single import ConditionResult

EXIT_TEMPLATE = Template(2, 1)  # W of the "mode left" claims: a quadratic without constant
Functions = dict[str, dict[str, Poly]]


def claims_of(model: object) -> LyapunovClaims:
    """``model``'s claims (:func:`symhop.models.claims.lyapunov_claims`); a
    :class:`~symhop.models.claims.LyapunovClaims` is returned as it is."""
    from symhop.models.claims import LyapunovClaims
    from symhop.models.lyapunov import lyapunov_claims

    return model if isinstance(model, LyapunovClaims) else lyapunov_claims(model)


def claims_polysystem(model: object, modes: Sequence[str] | None = None, jobs: int = 1
                      ) -> tuple[PolySystem, Functions]:
    """The exact closed loop of ``model`` (its claims, a spec or a hopper) and its
    functions, ``name -> mode -> polynomial``; ``modes`` restricts both."""
    import casadi as ca

    claims = claims_of(model)
    system = claims.system
    if modes is not None:
        known = [m.name for m in system.modes]
        for name in modes:
            if name not in known:
                raise ValueError(f"mode must be one of {', '.join(known)}; got {name!r}")
    if claims.not_polynomial:
        raise ValueError(claims.not_polynomial)
    try:
        ps = from_hybrid(system, modes=modes, jobs=jobs)
    except ValueError as exc:
        if not claims.hint:
            raise
        raise ValueError(f"cannot certify this controller per branch: {exc} "
                         f"{claims.hint}") from None
    x, p = ca.SX.sym("x", system.nx), ca.SX.sym("p", system.npar)
    values = [float(v) for v in system.params]
    done: dict[int, Poly] = {}  # one function shared by many modes is converted once
    functions: Functions = {}
    for name, per in claims.functions:
        by_mode = dict(per)
        for m in ps.modes:
            f = by_mode[m.name]
            if id(f) not in done:
                done[id(f)] = poly_of_casadi(f(x, p), x, p, values,
                                             f"function {name!r} of mode {m.name!r}")
            functions.setdefault(name, {})[m.name] = done[id(f)]
    return ps, functions


def conditions(claims: LyapunovClaims, ps: PolySystem, functions: Mapping[str, object],
               level: Fraction | None) -> list[Condition]:
    """The claims of the module docstring, for every mode and guard of ``ps``."""
    conds: list[Condition] = []
    ball = (None if claims.exit_set is None
            else Ball(claims.exit_set.center, claims.exit_set.scale))
    for m in ps.modes:
        for f in functions:
            conds.append(Condition("positivity", f, m.name,
                                   on_domain=claims.positivity_on_domain))
            conds.append(Condition("decrease", f, m.name, valid=claims.decrease_valid))
        if claims.exit_set is not None:
            conds.append(Condition("leave", "W", m.name, eps=claims.exit_set.eps, ball=ball,
                                   valid=True))
        if level is None:
            continue
        for name, c in zip(m.constraint_names, m.constraints):
            if name.startswith(claims.bound_prefixes):
                conds.append(Condition("bound", claims.sublevel, m.name, level=level,
                                       constraint=c, constraint_name=name))
    for g in ps.guards:
        for f in functions:
            conds.append(Condition("jump", f, g.source, guard=g.name))
    return conds


def code_record() -> dict[str, str]:
    """The installed version and the certifier's source digest."""
    from ..files.certificate import source_digest

    try:
        from importlib.metadata import version
        code_version = version("symhop")
    except Exception:  # noqa: BLE001 - not installed as a distribution: say so
        code_version = "unknown"
    return {"version": code_version, "source": source_digest()}


def origin(claims: LyapunovClaims, cone: str, level: Fraction | None,
           modes: Sequence[str] | None) -> dict[str, object]:
    """What a certificate of ``claims`` is about, enough to rebuild it (:func:`regenerate`):
    the model's own naming, then the run's settings.  A model loaded by the model loader
    (a ``target``) is named by its loader reference and has no modes, level or template."""
    out: dict[str, object] = dict(claims.origin)
    if "target" in out:
        out["cone"] = cone
    else:
        out.update({"modes": None if modes is None else list(modes), "cone": cone,
                    "level": str(level),
                    "templates": {"W": {"degree": EXIT_TEMPLATE.degree,
                                        "min_degree": EXIT_TEMPLATE.min_degree}}})
    out["code"] = code_record()
    return out


def outside_registry(org: Mapping[str, Any]) -> bool:
    """Whether the model ``org`` names is code outside the model registry (a module or a
    file), which verification imports only with ``--trust-model``
    (:func:`symhop.models.registry.outside_registry`)."""
    from symhop.models.registry import outside_registry as outside

    return "target" in org and outside(org["target"])


def regenerate(org: Mapping[str, Any], trust_model: bool = False
               ) -> tuple[PolySystem, Functions, list[Condition], np.ndarray | None]:
    """The system, functions and claims of the model ``org`` names, built again, and
    where its counterexamples are searched.

    A ``target`` outside the model registry is imported only with ``trust_model``: a
    certificate naming a module or a file would otherwise make verification run code
    that the file chose (``symhop verify --trust-model`` opts in)."""
    from symhop.models.lyapunov import claims_from_origin
    from symhop.models.registry import check_trusted

    if "target" in org:
        check_trusted(org["target"], trust_model)
    tpl = org.get("templates")
    want = {"W": {"degree": EXIT_TEMPLATE.degree, "min_degree": EXIT_TEMPLATE.min_degree}}
    if tpl is not None and tpl != want:
        raise ValueError(f"templates {tpl} are not this certifier's (W of degree "
                         f"{EXIT_TEMPLATE.degree})")
    claims = claims_from_origin(org)
    ps, functions = claims_polysystem(claims, org.get("modes"))
    level = None if org.get("level") is None else to_fraction(org["level"])
    return ps, functions, conditions(claims, ps, functions, level), _box(claims)


def _box(claims: LyapunovClaims) -> np.ndarray | None:
    return None if claims.box is None else np.array(claims.box, dtype=float)


@dataclass
class Certification:
    """The decided claims about one model (:func:`certify_claims`) and what it took."""

    run: Run
    claims: LyapunovClaims
    cone: str
    sublevel: Fraction | None  # the level of the bound claims (None: the model has none)
    convert_time: float
    certify_time: float

    @property
    def level(self) -> Fraction:
        """The level of the bound claims; ``ValueError`` for a model without them."""
        if self.sublevel is None:
            raise ValueError(f"model {self.model!r} has no bound claims, so no level")
        return self.sublevel

    @property
    def model(self) -> str:
        return str(dict(self.claims.origin)["model"])

    @property
    def controller(self) -> str:
        return str(dict(self.claims.origin).get("controller", "-"))

    @property
    def psi(self) -> str:
        return str(dict(self.claims.origin).get("psi", "-"))

    @property
    def seconds(self) -> float:
        return self.convert_time + self.certify_time

    def table(self) -> dict[str, dict[str, str]]:
        """``mode -> {claim -> status}`` with the guard and bound claims aggregated."""
        out: dict[str, dict[str, str]] = {}
        for r in self.run.results:
            c = r.condition
            row = out.setdefault(c.mode, {})
            key = c.rule.column(c)
            row[key] = c.rule.merge(c, row.get(key), r.status)
        return out

    def summary(self) -> dict[str, object]:
        """A JSON-ready summary (``symhop certify --json``): per model of the loader its
        claims; else also the law, the level and the per-mode table."""
        results = [r.summary() for r in self.run.results]
        if "target" in dict(self.claims.origin):
            return {"model": self.model, "cone": self.cone, "counts": self.run.counts(),
                    "seconds": round(self.seconds, 3), "results": results}
        return {
            "controller": self.controller, "psi": self.psi, "cone": self.cone,
            "level": str(self.sublevel), "counts": self.run.counts(),
            "convert_time": round(self.convert_time, 3),
            "certify_time": round(self.certify_time, 3),
            "modes": self.table(), "results": results,
        }


def certify_claims(model: object, cone: str = "sos", level: Fraction | None = None,
                   progress: Callable[[str], None] | None = None,
                   modes: Sequence[str] | None = None, jobs: int = 1,
                   cache: ClaimCache | None = None, scheduler: Any = None,
                   on_result: Callable[[ConditionResult], None] | None = None
                   ) -> Certification:
    """Decide every claim about ``model`` (a spec, a hopper, or its claims) on every mode
    (``jobs`` worker processes, or a Dask ``scheduler``; unchanged claims from ``cache``,
    re-checked).  ``level`` defaults to the model's; ``on_result`` is given each verdict
    as it arrives (:func:`certify.sos.decide.run.decide_conditions`)."""
    claims = claims_of(model)
    t0 = time.perf_counter()
    ps, functions = claims_polysystem(claims, modes, jobs)
    lvl = claims.level if level is None else to_fraction(level)
    t1 = time.perf_counter()
    if progress:
        progress(f"extracted {len(ps.modes)} modes, {len(ps.guards)} guards in {t1 - t0:.1f} s")
    conds = conditions(claims, ps, functions, lvl)
    box = _box(claims)
    first = [c for c in conds if c.kind != "bound"]
    run = decide_conditions(ps, first, functions, cone=cone, box=box,
                            exit_template=EXIT_TEMPLATE, jobs=jobs, cache=cache,
                            scheduler=scheduler, on_result=on_result)
    if progress:
        progress(f"{len(first)} decrease/positivity/jump/leave claims in "
                 f"{time.perf_counter() - t1:.1f} s")
    # A bound "on the certified sublevel set" needs that set certified: the sublevel
    # function must decrease in the mode.  Elsewhere only exact counterexamples are sought.
    decreasing = {r.condition.mode for r in run.results
                  if r.condition.kind == "decrease" and r.condition.function == claims.sublevel
                  and r.passed}
    results = {id(r.condition): r for r in run.results}
    why = (f"no SOS attempt: {claims.sublevel} decrease is not certified in this mode, so its "
           "sublevel set is not a certified invariant set; no counterexample found either")
    for solve_it in (True, False):
        bounds = [c for c in conds if c.kind == "bound" and (c.mode in decreasing) == solve_it]
        if bounds:
            sub = decide_conditions(ps, bounds, functions, cone=cone, box=box,
                                    no_solve="" if solve_it else why, jobs=jobs, cache=cache,
                                    scheduler=scheduler, on_result=on_result)
            results.update({id(r.condition): r for r in sub.results})
    run = Run(ps, [results[id(c)] for c in conds], run.functions,
              origin(claims, cone, lvl, modes))
    return Certification(run, claims, cone, lvl, t1 - t0, time.perf_counter() - t1)


__all__ = ["Certification", "EXIT_TEMPLATE", "certify_claims", "claims_of", "claims_polysystem",
           "conditions", "origin", "outside_registry", "regenerate"]
