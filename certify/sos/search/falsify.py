"""Exact counterexamples: numerical search, rational rounding, exact check.

A refutation is only reported when a *rational* point satisfies the defining
inequalities exactly (Fractions); the numerical search (random sampling in boxes,
then SLSQP polishing with exact polynomial gradients) only proposes candidates.

Where to look: the caller's box, or else (:func:`search_boxes`) the bounds the set's
own constraints imply on each variable (a univariate ``4 - x^2 >= 0`` gives
``[-2, 2]``) and, for an unbounded variable, boxes of growing size ``1, 10, 100, 1000``;
so a claim that fails only at ``x = 1.999`` of ``{x^2 <= 4}`` is refuted, not left
undecided because the default box stopped at 1.  The witness points of a claim's set
are found by :mod:`.witnesses`, with the same boxes and the same exact test.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Sequence

import numpy as np
from scipy.optimize import minimize

from ..poly.fastpoly import FastPoly, PolyBatch
from ..poly.polynomial import Poly

SCALES: tuple[float, ...] = (1.0, 10.0, 100.0, 1000.0)


def rationalize(x: Sequence[float] | np.ndarray, max_den: int = 10**6) -> list[Fraction]:
    """The nearest rationals with denominators ``<= max_den`` (a candidate for an exact test)."""
    return [Fraction(float(v)).limit_denominator(max_den) for v in x]


def exact_holds(point: Sequence[Fraction], objective: Poly, constraints: Sequence[Poly],
                equalities: Sequence[Poly] = ()) -> bool:
    """``objective(x) < 0``, every constraint ``>= 0``, every equality ``= 0``, exactly.

    A float screen rejects clear failures first (it only ever rejects: acceptance is
    exact); its slack is far above rounding error of the evaluation.
    """
    xf = [float(v) for v in point]
    if objective.evaluate_float(xf) > 1e-9 * (1 + _size(objective, xf)):
        return False
    if any(c.evaluate_float(xf) < -1e-9 * (1 + _size(c, xf)) for c in constraints):
        return False
    return (objective.evaluate(point) < 0 and all(c.evaluate(point) >= 0 for c in constraints)
            and all(e.evaluate(point) == 0 for e in equalities))


def _size(p: Poly, x: Sequence[float]) -> float:
    """``sum_a |c_a| |x^a|``: the scale of the float rounding error of ``p(x)``."""
    total = 0.0
    for mono, c in p.terms.items():
        term = abs(float(c))
        for v, e in zip(x, mono):
            if e:
                term *= abs(v) ** e
        total += term
    return total


def implied_bounds(constraints: Sequence[Poly], nvars: int) -> np.ndarray:
    """Per-variable ``[lo, hi]`` implied by the constraints that involve one variable only.

    A univariate ``c(x_i) >= 0`` confines ``x_i`` to the hull of the intervals between
    consecutive real roots where ``c`` is positive; ``inf`` where nothing is implied.
    """
    out = np.tile([-np.inf, np.inf], (nvars, 1))
    for c in constraints:
        used = {i for m in c.terms for i, e in enumerate(m) if e}
        if len(used) != 1:
            continue
        i = used.pop()
        deg = max(m[i] for m in c.terms)
        coeffs = [float(c.coeff(tuple(k if j == i else 0 for j in range(nvars))))
                  for k in range(deg, -1, -1)]
        roots = np.sort([r.real for r in np.roots(coeffs) if abs(r.imag) < 1e-12])
        cuts = [-np.inf, *roots, np.inf]
        feasible = []
        for a, b in zip(cuts[:-1], cuts[1:]):
            mid = (a + b) / 2 if np.isfinite(a) and np.isfinite(b) else (
                b - 1 if np.isfinite(b) else (a + 1 if np.isfinite(a) else 0.0))
            if np.polyval(coeffs, mid) >= 0:
                feasible.append((a, b))
        if feasible:
            out[i] = [max(out[i, 0], feasible[0][0]), min(out[i, 1], feasible[-1][1])]
    return out


def search_boxes(constraints: Sequence[Poly], nvars: int, box: np.ndarray | None
                 ) -> list[np.ndarray]:
    """The boxes to sample: ``box`` if given, else growing boxes cut to implied bounds."""
    if box is not None:
        return [np.asarray(box, dtype=float)]
    bounds = implied_bounds(constraints, nvars)
    out: list[np.ndarray] = []
    for s in SCALES:
        b = np.column_stack([np.maximum(bounds[:, 0], -s), np.minimum(bounds[:, 1], s)])
        b[:, 1] = np.maximum(b[:, 1], b[:, 0])
        if not any(np.array_equal(b, o) for o in out):
            out.append(b)
    return out


def affine_in(g: Poly) -> list[tuple[int, Poly, Poly]]:
    """``(i, a, b)`` for each variable ``x_i`` that ``g`` is affine in: ``g = a x_i + b``
    with ``a`` and ``b`` free of ``x_i`` (so ``g = 0`` is solved exactly by ``x_i = -b/a``
    at rational values of the other variables wherever ``a != 0``)."""
    n, out = g.nvars, []
    for i in range(n):
        if max((m[i] for m in g.terms), default=0) != 1:
            continue
        a = Poly(n, {m[:i] + (0,) + m[i + 1:]: c for m, c in g.terms.items() if m[i] == 1})
        b = Poly(n, {m: c for m, c in g.terms.items() if m[i] == 0})
        out.append((i, a, b))
    return out


class _Surface:
    """The surface ``g = 0`` a search is confined to: samples are moved onto it in floats
    (``x_i = -b(x)/a(x)``, one variable ``g`` is affine in after the other) and each
    rational candidate is put on it exactly before the exact test."""

    def __init__(self, g: Poly) -> None:
        self.g = g
        self.parts = [(i, FastPoly(a), FastPoly(b), a, b) for i, a, b in affine_in(g)]

    def project(self, x: np.ndarray) -> np.ndarray:
        """The samples ``x`` moved onto the surface (one copy per affine variable)."""
        out = []
        for i, af, bf, _, _ in self.parts:
            av, bv = af(x), bf(x)
            ok = np.abs(av) > 1e-9
            y = x[ok].copy()
            y[:, i] = -bv[ok] / av[ok]
            out.append(y)
        return np.concatenate(out) if out else x[:0]

    def exact(self, pt: list[Fraction], objective: Poly, constraints: Sequence[Poly]
              ) -> list[Fraction] | None:
        """``pt`` put exactly on ``g = 0`` (some affine variable re-solved) if that point
        passes :func:`exact_holds` with the equality ``g = 0``."""
        for i, _, _, a, b in self.parts:
            av = a.evaluate(pt)
            if av != 0:
                q = list(pt)
                q[i] = -b.evaluate(pt) / av
                if exact_holds(q, objective, constraints, (self.g,)):
                    return q
        return None


def find_violation(objective: Poly, constraints: Sequence[Poly], box: np.ndarray | None,
                   samples: int = 4000, polish: int = 6, seed: int = 0,
                   equality: Poly | None = None) -> list[Fraction] | None:
    """A rational ``x`` with ``objective(x) < 0`` and ``constraints >= 0`` (exact), and
    ``equality(x) = 0`` exactly when one is given (a guard's surface).

    ``box`` (``(n, 2)``) confines the search; ``None`` searches :func:`search_boxes`.  On a
    surface the samples are moved onto it by solving ``equality`` for a variable it is
    affine in (:func:`affine_in`; a surface affine in none is not searched: ``None``),
    since random samples of the box miss a surface of measure zero.
    """
    surface = None if equality is None else _Surface(equality)
    if surface is not None and not surface.parts:
        return None
    boxes = search_boxes(constraints, objective.nvars, box)
    obj = FastPoly(objective)
    cons = [FastPoly(c) for c in constraints]
    for k, b in enumerate(boxes):
        pt = _search_box(objective, constraints, obj, cons, b, samples // len(boxes),
                         polish if k == 0 else max(2, polish // 2), seed + k, surface)
        if pt is not None:
            return pt
    return None


def _search_box(objective: Poly, constraints: Sequence[Poly], obj: FastPoly,
                cons: list[FastPoly], box: np.ndarray, samples: int, polish: int, seed: int,
                surface: _Surface | None = None) -> list[Fraction] | None:
    rng = np.random.default_rng(seed)
    lo, hi = box[:, 0], box[:, 1]
    x = lo + (hi - lo) * rng.random((samples, len(lo)))
    if surface is not None:
        x = surface.project(x)
        samples = len(x)
        if not samples:
            return None

    def exact(pt: list[Fraction]) -> list[Fraction] | None:
        if surface is not None:
            return surface.exact(pt, objective, constraints)
        return pt if exact_holds(pt, objective, constraints) else None

    cval = np.column_stack([c(x) for c in cons]) if cons else np.zeros((samples, 0))
    viol = np.clip(-cval, 0, None).sum(axis=1) if cons else np.zeros(samples)
    fx = obj(x)
    scale = np.abs(fx).max() + 1e-300
    merit = fx / scale + 10.0 * viol
    order = np.argsort(merit)
    for k in order[:max(polish, 8)]:  # cheap pass: the best samples as they are
        for den in (10**3, 10**6):
            hit = exact(rationalize(list(x[k]), den))
            if hit is not None:
                return hit
    if polish <= 0:
        return None
    # polish from the best merits and from the least infeasible samples
    starts = list(dict.fromkeys(list(order[:polish]) + list(np.lexsort((merit, viol))[:polish])))
    batch = PolyBatch(constraints, objective.nvars)
    for k in starts:
        cand = _polish(x[k], obj, batch, lo, hi, scale,
                       equality=None if surface is None else FastPoly(surface.g))
        for den in (10**3, 10**6, 10**9):
            hit = exact(rationalize(cand, den))
            if hit is not None:
                return hit
    return None


def _polish(x0: np.ndarray, obj: FastPoly, cons: PolyBatch, lo: np.ndarray,
            hi: np.ndarray, scale: float, maxiter: int = 200,
            equality: FastPoly | None = None) -> np.ndarray:
    """SLSQP: minimise the objective subject to the constraints (with a small slack) and
    to ``equality = 0`` if given."""
    span = np.maximum(hi - lo, 1e-12)

    def f(y: np.ndarray) -> tuple[float, np.ndarray]:
        v, g = obj.value_grad(lo + span * y)
        return v / scale, g * span / scale

    constraints = [_slack(cons, lo, span, 1e-6)] if cons.k else []
    if equality is not None:
        eq = equality
        constraints.append({"type": "eq", "fun": lambda y: eq.value_grad(lo + span * y)[0],
                            "jac": lambda y: eq.value_grad(lo + span * y)[1] * span})
    res = minimize(f, (x0 - lo) / span, jac=True, method="SLSQP",
                   bounds=[(0.0, 1.0)] * len(lo), constraints=constraints,
                   options={"maxiter": maxiter, "ftol": 1e-12})
    return lo + span * np.clip(res.x, 0, 1)


def _slack(batch: PolyBatch, lo: np.ndarray, span: np.ndarray, eps: float
           ) -> dict[str, object]:
    """``c_k(x) - eps >= 0`` for all k, in the box's unit coordinates, with the Jacobian."""
    memo: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def at(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = y.tobytes()  # SLSQP asks for the values and the Jacobian at the same point
        if key not in memo:
            memo.clear()
            memo[key] = batch.value_jac(lo + span * y)
        return memo[key]

    return {"type": "ineq", "fun": lambda y: at(y)[0] - eps,
            "jac": lambda y: at(y)[1] * span[None, :]}


def affine_parts(field_: Sequence[Poly]) -> tuple[list[list[Fraction]], list[Fraction]] | None:
    """``(J, f0)`` with ``F(x) = J x + f0`` when every component has degree <= 1."""
    if any(f.degree() > 1 for f in field_):
        return None
    jac, f0 = [], []
    for f in field_:
        jac.append([f.coeff(tuple(1 if k == i else 0 for k in range(f.nvars)))
                    for i in range(f.nvars)])
        f0.append(f.coeff((0,) * f.nvars))
    return jac, f0


def _newton_polish(fs: Sequence[FastPoly], x: np.ndarray, steps: int = 8) -> np.ndarray:
    """A few Newton steps on ``F(x) = 0`` from SLSQP's point (least squares, so a
    singular Jacobian is harmless): SLSQP stops ~1e-7 from a root of a nonlinear field,
    too far for the rational rounding to hit an equilibrium with a denominator of
    ~1e6, such as the four-leg rest height ``z0 - M g / (4 k)``."""
    best, best_norm = x, float(np.sum([f.value_grad(x)[0] ** 2 for f in fs]))
    for _ in range(steps):
        vals, rows = zip(*(f.value_grad(x) for f in fs))
        step = np.linalg.lstsq(np.array(rows), -np.array(vals), rcond=None)[0]
        x = x + step
        norm = float(np.sum([f.value_grad(x)[0] ** 2 for f in fs]))
        if not np.isfinite(norm):
            break
        if norm < best_norm:
            best, best_norm = x, norm
    return best


def find_equilibrium(field_: Sequence[Poly], constraints: Sequence[Poly], box: np.ndarray | None,
                     samples: int = 2000, seed: int = 0) -> list[Fraction] | None:
    """A rational equilibrium ``F(x) = 0`` with every constraint ``>= 0`` (exact)."""
    box = search_boxes(constraints, len(field_), box)[0] if box is None else box
    rng = np.random.default_rng(seed)
    lo, hi = box[:, 0], box[:, 1]
    span = np.maximum(hi - lo, 1e-12)
    fs = [FastPoly(f) for f in field_]
    parts = affine_parts(field_)

    def resid(y: np.ndarray) -> tuple[float, np.ndarray]:
        x = lo + span * y
        total, grad = 0.0, np.zeros(len(y))
        for f in fs:
            v, g = f.value_grad(x)
            total += v * v
            grad += 2 * v * g * span
        return total, grad

    x = lo + (hi - lo) * rng.random((samples, len(lo)))
    norms = sum(f(x) ** 2 for f in fs)
    batch = PolyBatch(constraints, len(field_))
    ineqs = [_slack(batch, lo, span, 1e-7)] if constraints else []
    # with and without the set's constraints: SLSQP can stall on many constraints (a
    # ball on top of a mode's domain), and the exact check below enforces them anyway
    tries = [(k, cons) for k in np.argsort(norms)[:4] for cons in (ineqs, [])]
    tries = tries[:len(tries) if ineqs else 4]
    # and, last, from the box's centre: a random start can miss an equilibrium that a
    # centred one reaches (symhop-poly's four-leg rest height once its law was cubic)
    x = np.vstack([x, (lo + hi) / 2])
    tries += [(len(x) - 1, cons) for cons in ((ineqs, []) if ineqs else ([],))]
    for k, cons in tries:
        res = minimize(resid, (x[k] - lo) / span, jac=True, method="SLSQP",
                       bounds=[(0.0, 1.0)] * len(lo), constraints=cons,
                       options={"maxiter": 100, "ftol": 1e-14})
        cand = _newton_polish(fs, lo + span * np.clip(res.x, 0, 1))
        for den in (10**3, 10**6, 10**9):
            pt = rationalize(cand, den)
            for exact in ((parts, {}), _affine_slice(field_, cand)):
                if exact[0] is not None:
                    start = [exact[1].get(j, v) for j, v in enumerate(pt)]
                    got = _projected(start, *exact[0])
                    if got is not None and _is_equilibrium(got, field_, constraints):
                        return got
            if _is_equilibrium(pt, field_, constraints):
                return pt
    return None


def _is_equilibrium(pt: Sequence[Fraction], field_: Sequence[Poly],
                    constraints: Sequence[Poly]) -> bool:
    return (all(f.evaluate(pt) == 0 for f in field_)
            and all(c.evaluate(pt) >= 0 for c in constraints))


def _projected(pt: list[Fraction], jac: list[list[Fraction]], f0: list[Fraction]
               ) -> list[Fraction] | None:
    """``pt`` moved by the least-norm step onto ``J x + f0 = 0``, exactly (``None``: no
    such step: the rows are dependent and inconsistent)."""
    from ..exact.rounding import _solve_exact

    r = [f0[i] + sum(jac[i][j] * pt[j] for j in range(len(pt))) for i in range(len(jac))]
    jjt = [[sum((a * b for a, b in zip(ri, rj)), Fraction(0)) for rj in jac] for ri in jac]
    y = _solve_exact(jjt, [-v for v in r])
    if y is None:
        return None
    return [pt[j] + sum(jac[i][j] * y[i] for i in range(len(jac))) for j in range(len(pt))]


Affine = tuple[list[list[Fraction]], list[Fraction]]


def _affine_slice(field_: Sequence[Poly], cand: np.ndarray
                  ) -> tuple[Affine | None, dict[int, Fraction]]:
    """``(J, f0)`` of ``F`` with the coordinates that are plain numbers at ``cand`` (0,
    or a decimal of three digits: a rest state's rates and angles) held there, when ``F``
    is affine in the others (the four-leg rest height ``z0 - M g / (4 k)`` of a law
    that is cubic in the rates: its exact parameters give no small denominator), and the
    held values; ``(None, {})`` when there is no such slice."""
    n = len(cand)
    held = {j: Fraction(float(v)).limit_denominator(1000) for j, v in enumerate(cand)}
    held = {j: q for j, q in held.items() if abs(float(q) - float(cand[j])) <= 1e-12}
    if not held or len(held) == n:
        return None, {}
    subs = [Poly.const(n, held[j]) if j in held else Poly.var(n, j) for j in range(n)]
    return affine_parts([f.compose(subs) for f in field_]), held


__all__: Sequence[str] = ("affine_in", "exact_holds", "find_equilibrium", "find_violation",
                          "implied_bounds", "rationalize", "search_boxes")
