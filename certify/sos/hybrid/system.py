"""Hybrid systems with polynomial data, and their exact extraction from CasADi.

:class:`PolySystem` is what the certifier and the verifier read: per mode the
closed-loop vector field ``F(x)`` and the domain ``{h_j(x) >= 0}``, per guard the guard
function ``g`` (the guard set is ``g = 0`` in the source domain) and the reset.  All
coefficients are exact rationals, and the whole object round-trips through JSON.

:func:`from_hybrid` builds one from a :class:`symhop.hybrid.HybridSystem` with
:mod:`certify.symbolic`: the CasADi graph is replayed with every constant and every
parameter the exact rational of its double (:data:`certify.sos.hybrid.casadi_poly.NUMBERS`,
``9.81 -> 5522665578596843/562949953421312``): the numbers the deployed code runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Mapping, Sequence

if TYPE_CHECKING:
    import sympy

from ..poly.polynomial import Poly
from .casadi_poly import (
    NotPolynomial,
    casadi_to_polys,
    check_parameter_values,
    check_state_ops,
    parameter_values,
)


@dataclass(frozen=True)
class PolyMode:
    """One mode: ``xdot = F(x)`` on ``{x : h_j(x) >= 0}``."""

    name: str
    flow: tuple[Poly, ...]
    domain: tuple[Poly, ...] = ()
    domain_names: tuple[str, ...] = ()
    constraints: tuple[Poly, ...] = ()
    constraint_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for what in ("domain", "constraint"):
            polys = getattr(self, "domain" if what == "domain" else "constraints")
            given = getattr(self, f"{what}_names")
            names = given or tuple(f"{what[0]}{j}" for j in range(len(polys)))
            if len(names) != len(polys):
                raise ValueError(f"mode {self.name!r}: {len(polys)} {what} polynomials but "
                                 f"{len(names)} names")
            object.__setattr__(self, f"{what}_names", tuple(names))
            twice = sorted({n for n in names if names.count(n) > 1})
            if twice:
                # a condition names its set by these: a repeated name would be ambiguous
                raise ValueError(f"mode {self.name!r}: {what} name {twice[0]!r} is used "
                                 "twice")


@dataclass(frozen=True)
class PolyGuard:
    """``source -> target`` on ``{g = 0} cap D_source``, with ``x+ = r(x)`` (``None``: identity)."""

    name: str
    source: str
    target: str
    function: Poly
    reset: tuple[Poly, ...] | None = None


@dataclass(frozen=True)
class PolySystem:
    """A hybrid system with polynomial flows, domains, guards and resets (problem data)."""

    name: str
    state_names: tuple[str, ...]
    modes: tuple[PolyMode, ...]
    guards: tuple[PolyGuard, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.state_names)
        seen = set()
        for m in self.modes:
            if m.name in seen:
                raise ValueError(f"duplicate mode name {m.name!r}")
            seen.add(m.name)
            if len(m.flow) != n:
                raise ValueError(f"mode {m.name!r}: flow has {len(m.flow)} components, "
                                 f"expected {n}")
            for p in (*m.flow, *m.domain, *m.constraints):
                if p.nvars != n:
                    raise ValueError(f"mode {m.name!r}: polynomial in {p.nvars} variables, "
                                     f"expected {n}")
        guard_names: set[str] = set()
        for g in self.guards:
            if g.name in guard_names:
                # guard() would silently return the first of the two
                raise ValueError(f"duplicate guard name {g.name!r}")
            guard_names.add(g.name)
            if g.function.nvars != n or any(r.nvars != n for r in g.reset or ()):
                raise ValueError(f"guard {g.name!r}: polynomial not in {n} variables")
            for end in (g.source, g.target):
                if end not in seen:
                    raise ValueError(f"guard {g.name!r}: mode {end!r} does not exist")
            if g.reset is not None and len(g.reset) != n:
                raise ValueError(f"guard {g.name!r}: reset has {len(g.reset)} components")

    @property
    def nx(self) -> int:
        return len(self.state_names)

    def mode(self, name: str) -> PolyMode:
        for m in self.modes:
            if m.name == name:
                return m
        raise ValueError(f"system {self.name!r} has no mode {name!r}")

    def guard(self, name: str) -> PolyGuard:
        for g in self.guards:
            if g.name == name:
                return g
        raise ValueError(f"system {self.name!r} has no guard {name!r}")

    # -- JSON -------------------------------------------------------------------------
    def to_json(self) -> dict[str, object]:
        return {
            "name": self.name,
            "state_names": list(self.state_names),
            "modes": [{"name": m.name, "flow": [f.to_json() for f in m.flow],
                       "domain": [h.to_json() for h in m.domain],
                       "domain_names": list(m.domain_names),
                       "constraints": [c.to_json() for c in m.constraints],
                       "constraint_names": list(m.constraint_names)} for m in self.modes],
            "guards": [{"name": g.name, "source": g.source, "target": g.target,
                        "function": g.function.to_json(),
                        "reset": None if g.reset is None else [r.to_json() for r in g.reset]}
                       for g in self.guards],
        }

    @staticmethod
    def from_json(data: Mapping[str, Any]) -> "PolySystem":
        names = tuple(str(s) for s in data["state_names"])
        n = len(names)
        modes = tuple(
            PolyMode(str(m["name"]), tuple(Poly.from_json(n, f) for f in m["flow"]),
                     tuple(Poly.from_json(n, h) for h in m["domain"]),
                     tuple(str(s) for s in m.get("domain_names", ())),
                     tuple(Poly.from_json(n, c) for c in m.get("constraints", [])),
                     tuple(str(s) for s in m.get("constraint_names", ())))
            for m in data["modes"]
        )
        guards = tuple(
            PolyGuard(str(g["name"]), str(g["source"]), str(g["target"]),
                      Poly.from_json(n, g["function"]),
                      None if g["reset"] is None else tuple(Poly.from_json(n, r)
                                                            for r in g["reset"]))
            for g in data["guards"]
        )
        return PolySystem(str(data["name"]), names, modes, guards)


# -- from sympy / CasADi -------------------------------------------------------------------
def poly_from_sympy(expr: "sympy.Expr", gens: "Sequence[sympy.Symbol]") -> Poly:
    """An exact :class:`Poly` from a sympy expression polynomial in ``gens`` over QQ."""
    from sympy.polys.polyerrors import CoercionFailed, PolynomialError

    from ...symbolic import ConversionError, as_poly

    try:
        p = as_poly(expr, gens, domain="QQ")
    except (CoercionFailed, PolynomialError) as exc:  # irrational (sqrt(2)): not over QQ
        raise ConversionError(f"not a polynomial with rational coefficients: {exc}") from None
    terms = {}
    for mono, c in p.rep.terms():
        q = p.domain.to_sympy(c)
        if not q.is_Rational:
            raise ConversionError(f"coefficient {q} is not rational")
        terms[tuple(mono)] = Fraction(int(q.p), int(q.q))
    return Poly(len(gens), terms)


class _Converter:
    """CasADi ``(x, p)`` expressions -> :class:`Poly` in ``x`` with ``p`` substituted."""

    def __init__(self, nx: int, param_values: Sequence[float]) -> None:
        import casadi as ca

        self.x = ca.SX.sym("x", nx)
        self.p = ca.SX.sym("p", len(param_values))
        self.param_values = list(param_values)
        self.values = parameter_values(param_values)

    def __call__(self, expr: object, what: str) -> list[Poly]:
        check_parameter_values(expr, self.x, self.p, self.param_values, what)
        if self.values is not None:
            try:  # the tape replayed on exact polynomials, without sympy (casadi_poly.py)
                return casadi_to_polys(expr, self.x, self.p, self.values)
            except NotPolynomial:
                pass  # the sympy route decides, and names what is not polynomial
        return self._sympy_route(expr, what)

    def _sympy_route(self, expr: object, what: str) -> list[Poly]:
        import sympy

        from ...symbolic import ConversionError, to_sympy

        xs = sympy.symbols(f"x0:{int(self.x.numel())}")
        ps = sympy.symbols(f"p0:{len(self.param_values)}") if self.param_values else ()
        subs = _sympy_values(ps, self.param_values)
        try:
            check_state_ops(expr, self.x, self.p, what)
            mat = to_sympy(expr, [self.x, self.p], [xs, ps])  # type: ignore[arg-type]
            return [poly_from_sympy(sympy.expand(e.xreplace(subs)), xs) for e in mat]
        except ConversionError as exc:
            raise ValueError(f"{what} is not polynomial in the state: {exc}") from None


def from_hybrid(system: object, params: Sequence[float] | None = None,
                modes: Sequence[str] | None = None, jobs: int = 1) -> PolySystem:
    """Exact polynomial data of a :class:`symhop.hybrid.HybridSystem` (closed loops).

    Parameters
    ----------
    system : symhop.hybrid.HybridSystem
    params : sequence of float, optional
        Parameter values (default ``system.params``), read as
        :func:`certify.sos.hybrid.casadi_poly.parameter_values` reads them.
    modes : sequence of str, optional
        Restrict to these modes (and the guards between them).
    jobs : int
        Forked worker processes sharing the modes (1: this process).

    Raises
    ------
    ValueError
        A flow, domain, guard or reset that is not polynomial in the state (``sin`` of
        the exact kinematics, a saturation), naming it.
    """
    import multiprocessing as mp

    from symhop.hybrid import HybridSystem

    from ..decide.workers import fork_is_safe, worker_pool

    if not isinstance(system, HybridSystem):
        raise ValueError(f"system must be a HybridSystem, got {type(system).__name__}")
    values = list(system.params if params is None else params)
    keep = [m.name for m in system.modes if modes is None or m.name in set(modes)]
    parts = [keep[i::jobs] for i in range(max(1, min(jobs, len(keep))))]
    if len(parts) > 1 and fork_is_safe():  # else in this process (workers.py says why)
        # sympy is the cost (~0.1 s a mode): modes are independent, so forked workers
        # (which inherit ``system``; its CasADi functions need not be pickled) share it
        _EXTRACT.update(system=system, values=values, keep=set(keep))
        try:
            # the block's end joins the pool; an exception kills its workers (workers.py)
            with worker_pool(len(parts), mp.get_context("fork")) as pool:
                pieces = list(pool.map(_extract_part, parts))
        finally:
            _EXTRACT.clear()
    else:
        pieces = [_extract(system, values, set(keep), part) for part in parts]
    by_mode = {m.name: m for ms, _ in pieces for m in ms}
    by_guard = {g.name: g for _, gs in pieces for g in gs}
    out_modes = tuple(by_mode[name] for name in keep)
    guards = tuple(by_guard[g.name] for g in system.guards if g.name in by_guard)
    return PolySystem(system.name, tuple(system.state_names), out_modes, guards)


_EXTRACT: dict[str, Any] = {}


def _extract_part(part: list[str]) -> tuple[list[PolyMode], list[PolyGuard]]:
    return _extract(_EXTRACT["system"], _EXTRACT["values"], _EXTRACT["keep"], part)


def _extract(system: Any, values: Sequence[float], keep: set[str], part: Sequence[str]
             ) -> tuple[list[PolyMode], list[PolyGuard]]:
    """The modes named in ``part`` and the guards leaving them (into ``keep``)."""
    import casadi as ca

    conv = _Converter(system.nx, values)
    x, p = conv.x, conv.p
    mine = set(part)
    out_modes = []
    for m in system.modes:
        if m.name not in mine:
            continue
        u = m.feedback(x, p) if m.feedback is not None else ca.SX.zeros(system.nu)
        flow = conv(m.flow(x, u, p), f"flow of mode {m.name!r}")
        dom = [conv(h(x, p), f"domain[{j}] of mode {m.name!r}")[0]
               for j, h in enumerate(m.domain)]
        dnames = tuple(h.name() for h in m.domain)
        cons = tuple(conv(c.function(x, p), f"constraint {c.name!r} of mode {m.name!r}")[0]
                     for c in m.constraints)
        out_modes.append(PolyMode(m.name, tuple(flow), tuple(dom), dnames, cons,
                                  tuple(c.name for c in m.constraints)))
    guards = []
    for g in system.guards:
        if g.source in mine and g.target in keep:
            fn = conv(g.function(x, p), f"guard {g.name!r}")[0]
            reset = None if g.reset is None else tuple(conv(g.reset(x, p),
                                                            f"reset of {g.name!r}"))
            guards.append(PolyGuard(g.name, g.source, g.target, fn, reset))
    return out_modes, guards


def _sympy_values(symbols: Sequence[Any], values: Sequence[float]) -> dict[Any, Any]:
    """``symbol -> value`` for the sympy route, read as :func:`parameter_values` reads
    them (the one reading; a non-finite value raises the sympy route's named error)."""
    import sympy

    from ...symbolic import exact_rational

    exact = parameter_values(values)
    if exact is None:
        return {s: exact_rational(v, "exact") for s, v in zip(symbols, values)}
    return {s: sympy.Rational(q.numerator, q.denominator) for s, q in zip(symbols, exact)}


def poly_of_casadi(expr: Any, x: Any, p: Any, param_values: Sequence[float],
                   what: str = "the expression") -> Poly:
    """An ``(x, p)`` CasADi scalar expression as an exact polynomial in ``x``."""
    import casadi as ca

    from ...symbolic import to_sympy

    check_parameter_values(expr, x, p, param_values, what)
    values = parameter_values(param_values)
    if values is not None:
        try:
            polys = casadi_to_polys(expr, x, p, values)
            if len(polys) == 1:
                return polys[0]
        except NotPolynomial:
            pass
    import sympy

    xs = sympy.symbols(f"x0:{int(ca.SX(x).numel())}")
    ps = sympy.symbols(f"p0:{len(param_values)}")
    subs = _sympy_values(ps, param_values)
    check_state_ops(expr, x, p, what)
    e = to_sympy(expr, [x, p], [xs, ps])[0]
    return poly_from_sympy(sympy.expand(e.xreplace(subs)), xs)
