"""Exact algebra of the audit: CasADi to sympy, the numerator over one denominator, and
the exact reduction of ``sin``/``cos`` modulo ``s^2 + c^2 - 1``."""

from __future__ import annotations

import casadi as ca
import sympy
from sympy import QQ
from sympy.polys.fields import FracField

from symhop.models.identities import Variables

from ..symbolic import function_to_sympy


def symbols(names: tuple[str, ...]) -> tuple[sympy.Symbol, ...]:
    """One sympy symbol per name."""
    return tuple(sympy.Symbol(n) for n in names)


def sympy_of(v: Variables, exprs: ca.SX) -> sympy.Matrix:
    """``exprs`` (CasADi, in the variables' ``x, u, p``) as a sympy column, exactly."""
    f = ca.Function("claim", [v.x, v.u, v.p], [ca.vec(exprs)])
    return function_to_sympy(f, [symbols(v.state_names), symbols(v.input_names),
                                 symbols(v.param_names)])[0]


def _trig_to_algebraic(expr: sympy.Expr) -> tuple[sympy.Expr, list[sympy.Expr]]:
    """Replace ``sin(a), cos(a)`` of each angle ``a`` (a symbol) by symbols ``sin_a,
    cos_a``; return the relations ``sin_a^2 + cos_a^2 - 1``."""
    rel = []
    rep = {}
    angles = set()
    for atom in expr.atoms(sympy.sin, sympy.cos):
        arg = atom.args[0]
        if not arg.is_Symbol:
            raise ValueError(f"trig of a non-symbol {arg}: outside the exact reduction")
        angles.add(arg)
    for a in sorted(angles, key=str):
        s_, c_ = sympy.Symbol(f"sin_{a.name}"), sympy.Symbol(f"cos_{a.name}")
        rep[sympy.sin(a)] = s_
        rep[sympy.cos(a)] = c_
        rel.append(s_**2 + c_**2 - 1)
    return expr.xreplace(rep), rel


def numerator(expr: sympy.Expr) -> tuple[sympy.Expr, list[sympy.Expr]]:
    """Numerator polynomial of ``expr`` over one common denominator (trig reduced modulo
    ``s^2 + c^2 - 1``), and the trig relations; exact arithmetic over ``QQ``."""
    alg, rel = _trig_to_algebraic(sympy.sympify(expr))
    syms = sorted(alg.free_symbols.union(*[r.free_symbols for r in rel]), key=str)
    if not syms:
        return sympy.nsimplify(alg) if alg.is_number else alg, rel
    try:
        field = FracField(syms, QQ)
        element = field.from_expr(alg)
    except (ValueError, TypeError, sympy.CoercionFailed) as err:
        raise ValueError(f"not a rational function: {str(alg)[:80]} ({err})") from None
    num = _reducednumerator(element, field, rel)
    return num.as_expr(), rel


def _reducednumerator(element, field, rel):
    num = element.numer
    if rel and num:
        # the relations have coprime leading monomials: a Groebner basis, so the
        # remainder is the unique normal form and is zero iff num is in the ideal
        num = num.rem([field.ring.from_expr(r) for r in rel])
    return num


def denominator(expr: sympy.Expr) -> sympy.Expr:
    """The common denominator of ``expr`` (trig reduced as in :func:`numerator`)."""
    alg, rel = _trig_to_algebraic(sympy.sympify(expr))
    syms = sorted(alg.free_symbols.union(*[r.free_symbols for r in rel]), key=str)
    if not syms:
        return sympy.Integer(1)
    return FracField(syms, QQ).from_expr(alg).denom.as_expr()


def trig_syms(expr: sympy.Expr) -> set[sympy.Symbol]:
    """The ``sin_<angle>``, ``cos_<angle>`` symbols of :func:`numerator`'s reduction in ``expr``."""
    return {s for s in expr.free_symbols if s.name.startswith(("sin_", "cos_"))}
