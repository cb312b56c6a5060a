"""The paper's Lyapunov claims on the hopper, mode by mode and branch by branch.

For every mode (contact set x branch of ``psi = sign(V - V_LC*)``) of a hopper built
by :func:`symhop.hopper.build_hopper`, with its literal closed loop extracted exactly:

* ``positivity`` of ``V1`` (eq 13) and ``V2`` (eq 26), globally;
* ``decrease`` of ``V1`` and ``V2`` on the mode's domain, non-strict (the paper's
  eqs 22/25 and 33/34 claim ``<= 0``);
* ``jump``: non-increase across every guard (identity resets, one function for all
  modes: trivially true, listed for completeness);
* ``leave``: the mode is left in finite time from ``D_m cap B`` (a searched quadratic
  ``W`` with ``Wdot <= -eps``), refuted by an equilibrium of the closed loop inside
  the domain (the body then rests in that contact set forever);
* ``bound``: each of the mode's constraints (body above ground, compression below
  ``c_max``, actuator stroke ``|u_i| <= u_max``) on ``D_m cap {V2 <= level}``.

``psi = sat`` and the exact kinematics are not polynomial: they raise a ValueError
that names the reason.

A law may name its own functions instead of ``V1, V2``: ``lyapunov_functions(model,
contact)`` (one CasADi expression per name, per contact set) and ``sublevel_function``
(the one whose sublevel set carries the bounds), as ``symhop-poly`` does
(:mod:`symhop.hopper.law_poly`: ``E``, ``V1``, ``V2H``).  The same claims are then made
about those functions, per mode.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from symhop.hopper.params import PARAM_NAMES, HopperParams
from symhop.hopper.system import Hopper

from ..cache.store import ClaimCache
from ..claims.conditions import Ball, Condition
from ..decide.run import Run, Template, decide_conditions
from ..hybrid.system import PolySystem, from_hybrid, poly_of_casadi
from ..poly.polynomial import Poly, to_fraction

EXIT_TEMPLATE = Template(2, 1)  # W of the "mode left" claims: a quadratic without constant

#: Where counterexamples are searched: z, theta, phi [m, rad], rates [m/s, rad/s].
BOX = np.array([[0.0, 4.0], [-0.5, 0.5], [-0.5, 0.5], [-10.0, 10.0], [-3.0, 3.0], [-3.0, 3.0]])
LEAVE_EPS = Fraction(1, 100)
#: The bounds checked on the sublevel set: actuator stroke and leg compression (the
#: body-above-ground constraint is implied in contact modes by the compression one).
BOUND_PREFIXES: tuple[str, ...] = ("stroke_", "compression_")


@dataclass
class HopperCertification:
    run: Run
    controller: str
    psi: str
    cone: str
    level: Fraction
    convert_time: float
    certify_time: float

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
        return {
            "controller": self.controller, "psi": self.psi, "cone": self.cone,
            "level": str(self.level), "counts": self.run.counts(),
            "convert_time": round(self.convert_time, 3),
            "certify_time": round(self.certify_time, 3),
            "modes": self.table(),
            "results": [r.summary() for r in self.run.results],
        }


def hopper_polysystem(hopper: Hopper, modes: Sequence[str] | None = None, jobs: int = 1
                      ) -> tuple[PolySystem, dict[str, Poly]]:
    """Exact closed-loop data of a :class:`symhop.hopper.system.Hopper` and ``V1, V2``.

    ``modes`` restricts the extraction to those modes (and the guards between them).
    """
    system, model = hopper.system, hopper.model
    if modes is not None:
        known = [m.name for m in system.modes]
        for name in modes:
            if name not in known:
                raise ValueError(f"mode must be one of {', '.join(known)}; got {name!r}")
    if model.kinematics != "small":
        raise ValueError("kinematics must be 'small' for certification: the exact kinematics "
                         "has sin/cos, not polynomial")
    try:
        ps = from_hybrid(system, modes=modes, jobs=jobs)
    except ValueError as exc:
        raise ValueError(f"cannot certify this controller per branch: {exc} (a saturation, "
                         "psi='sat', or a smooth switch such as tanh is not polynomial; the "
                         "paper law with psi='sign' is, branch by branch)") from None
    values = list(system.params)
    funcs = {name: poly_of_casadi(getattr(model, name)(), model.x, model.p, values)
             for name in ("V1", "V2")}
    return ps, funcs


def mode_functions(hopper: Hopper, ps: PolySystem, funcs: dict[str, Poly]
                   ) -> tuple[dict[str, dict[str, Poly]], str]:
    """``function -> mode -> polynomial`` of the claims, and the sublevel function's name.

    The law's ``lyapunov_functions(model, contact)`` when it has them (exact, per contact
    set), else the paper's ``funcs`` (``V1, V2``) in every mode, with sublevel ``V2``."""
    own = getattr(hopper.controller, "lyapunov_functions", None)
    if own is None:
        return {f: {m.name: p for m in ps.modes} for f, p in funcs.items()}, "V2"
    model, values = hopper.model, list(hopper.system.params)
    out: dict[str, dict[str, Poly]] = {}
    for m in ps.modes:
        contact = hopper.system.modes[hopper.system.mode_index(m.name)].contact
        for f, expr in own(model, contact).items():
            out.setdefault(f, {})[m.name] = poly_of_casadi(expr, model.x, model.p, values)
    return out, str(getattr(hopper.controller, "sublevel_function", "V2"))


def hopper_conditions(ps: PolySystem, funcs: Mapping[str, object], level: Fraction,
                      params: HopperParams, sublevel: str = "V2") -> list[Condition]:
    """The claims of every mode of ``ps`` about the functions named in ``funcs``; the
    bounds on ``{sublevel <= level}``."""
    conds: list[Condition] = []
    z0 = to_fraction(params.z0)
    half = Fraction(1, 2)
    ball = Ball((z0,) + (Fraction(0),) * 5,
                (half, half, half, Fraction(10), Fraction(3), Fraction(3)))
    for m in ps.modes:
        for f in funcs:
            conds.append(Condition("positivity", f, m.name, on_domain=False))
            conds.append(Condition("decrease", f, m.name, valid=True))
        conds.append(Condition("leave", "W", m.name, eps=LEAVE_EPS, ball=ball, valid=True))
        for name, c in zip(m.constraint_names, m.constraints):
            if not name.startswith(BOUND_PREFIXES):
                continue
            conds.append(Condition("bound", sublevel, m.name, level=level, constraint=c,
                                   constraint_name=name))
    for g in ps.guards:
        for f in funcs:
            conds.append(Condition("jump", f, g.source, guard=g.name))
    return conds


def default_level(params: HopperParams) -> Fraction:
    """``V2`` of a rest state half a metre below the desired apex, ``(g/2)^2/2`` [J^2/kg^2]."""
    return (to_fraction(params.g) / 2) ** 2 / 2


def origin(hopper: Hopper, cone: str, level: Fraction, modes: Sequence[str] | None
           ) -> dict[str, object]:
    """What a certificate of ``hopper`` is about, enough to rebuild it (:func:`regenerate`)."""
    from ..files.certificate import source_digest

    try:
        from importlib.metadata import version
        code_version = version("symhop")
    except Exception:  # noqa: BLE001 - not installed as a distribution: say so
        code_version = "unknown"
    return {
        "model": "hopper", "controller": hopper.controller.name,
        "psi": str(getattr(hopper.controller, "psi", "-")),
        "kinematics": hopper.model.kinematics,
        "params": {name: repr(float(getattr(hopper.params, name))) for name in PARAM_NAMES},
        "modes": None if modes is None else list(modes), "cone": cone, "level": str(level),
        "templates": {"W": {"degree": EXIT_TEMPLATE.degree,
                            "min_degree": EXIT_TEMPLATE.min_degree}},
        "code": {"version": code_version, "source": source_digest()},
    }


def regenerate(org: Mapping[str, Any]) -> tuple[PolySystem, dict[str, dict[str, Poly]],
                                               list[Condition]]:
    """The system, functions and claims of the hopper that ``org`` names, re-extracted."""
    from symhop.hopper import build_hopper, make_controller

    names = set(org["params"])
    if names != set(PARAM_NAMES):
        missing, extra = sorted(set(PARAM_NAMES) - names), sorted(names - set(PARAM_NAMES))
        raise ValueError(f"params must list every hopper parameter exactly (missing "
                         f"{missing}, unknown {extra})")
    tpl = org["templates"]
    if tpl != {"W": {"degree": EXIT_TEMPLATE.degree, "min_degree": EXIT_TEMPLATE.min_degree}}:
        raise ValueError(f"templates {tpl} are not this certifier's (W of degree "
                         f"{EXIT_TEMPLATE.degree})")
    params = HopperParams(**{k: float(v) for k, v in org["params"].items()})
    hopper = build_hopper(params, make_controller(org["controller"], org["psi"]),
                          org["kinematics"])
    if str(getattr(hopper.controller, "psi", "-")) != org["psi"]:
        raise ValueError(f"psi {org['psi']!r} is not the controller's")
    ps, funcs = hopper_polysystem(hopper, org["modes"])
    functions, sublevel = mode_functions(hopper, ps, funcs)
    conds = hopper_conditions(ps, functions, to_fraction(org["level"]), params, sublevel)
    return ps, functions, conds


def certify_hopper(hopper: Hopper, cone: str = "sos", level: Fraction | None = None,
                   progress: Callable[[str], None] | None = None,
                   modes: Sequence[str] | None = None, jobs: int = 1,
                   cache: ClaimCache | None = None, scheduler: Any = None
                   ) -> HopperCertification:
    """Run every claim on every mode of ``hopper`` (``jobs`` worker processes, or the
    claims on a Dask ``scheduler``; unchanged claims from ``cache``, re-checked).

    ``level`` defaults to :func:`default_level`.
    """
    t0 = time.perf_counter()
    ps, funcs = hopper_polysystem(hopper, modes, jobs)
    params = hopper.params
    lvl = default_level(params) if level is None else to_fraction(level)
    t1 = time.perf_counter()
    if progress:
        progress(f"extracted {len(ps.modes)} modes, {len(ps.guards)} guards in {t1 - t0:.1f} s")
    functions, sublevel = mode_functions(hopper, ps, funcs)
    conds = hopper_conditions(ps, functions, lvl, params, sublevel)
    first = [c for c in conds if c.kind != "bound"]
    run = decide_conditions(ps, first, functions, cone=cone, box=BOX, exit_template=EXIT_TEMPLATE,
                            jobs=jobs, cache=cache, scheduler=scheduler)
    if progress:
        progress(f"{len(first)} decrease/positivity/jump/leave claims in "
                 f"{time.perf_counter() - t1:.1f} s")
    # A bound "on the certified sublevel set" needs that set certified: the sublevel
    # function must decrease in the mode.  Elsewhere only exact counterexamples are sought.
    decreasing = {r.condition.mode for r in run.results
                  if r.condition.kind == "decrease" and r.condition.function == sublevel
                  and r.passed}
    results = {id(r.condition): r for r in run.results}
    why = (f"no SOS attempt: {sublevel} decrease is not certified in this mode, so its "
           "sublevel set is not a certified invariant set; no counterexample found either")
    for solve_it in (True, False):
        bounds = [c for c in conds if c.kind == "bound"
                  and (c.mode in decreasing) == solve_it]
        if bounds:
            sub = decide_conditions(ps, bounds, functions, cone=cone, box=BOX,
                                    no_solve="" if solve_it else why, jobs=jobs, cache=cache,
                                    scheduler=scheduler)
            results.update({id(r.condition): r for r in sub.results})
    run = Run(ps, [results[id(c)] for c in conds], run.functions,
              origin(hopper, cone, lvl, modes))
    t2 = time.perf_counter()
    controller = hopper.controller.name
    psi = str(getattr(hopper.controller, "psi", "-"))
    return HopperCertification(run, controller, psi, cone, lvl, t1 - t0, t2 - t1)
