"""C^1 Lohner steps with compiled Taylor steps: :func:`certify.region.flow.advance`'s
contract, its two validated steps made in C.

:class:`CompiledVectorfield` holds the compiled ``f`` and variational ``ext`` of a
:class:`certify.region.flow.Vectorfield` (the same CasADi graphs).  :func:`advance`
starts the variational step from the set's box joined with its centre's ball (the
mean-value form uses the box step's Jacobian on the segments from the centre), makes
the box step and the centre step with
one length (the shorter accepted length; the box step is redone at it when the centre
step was shortened, and equal lengths are checked) and returns the
:class:`certify.region.flow.Advance` of the two, each wrapped as a
:class:`~certify.region.compiled.field.BallStep` (the interface of
:class:`certify.region.taylor.Step`, its sums evaluated in C).  The Lohner algebra
(QR frame, mean-value form) stays in arb.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .field import CompiledField, StepFailed, intervals_of

__all__ = ["CompiledVectorfield", "compile_flow", "compile_flows", "with_compiled", "advance"]


@dataclass(frozen=True)
class CompiledVectorfield:
    """The compiled ``f`` and ``ext`` of a vector field of dimension ``n``."""

    name: str
    n: int
    f: CompiledField
    ext: CompiledField

    def advance(self, enc: Any, params: Sequence[Any], h: float, order: int) -> Any:
        """:func:`advance` of this field."""
        return advance(self, enc, params, h, order)


def compile_flow(field: Any) -> CompiledVectorfield:
    """Compile a :class:`certify.region.flow.Vectorfield` (cached on disk)."""
    return compile_flows([field])[0]


def compile_flows(fields: Sequence[Any]) -> list[CompiledVectorfield]:
    """Compile several :class:`certify.region.flow.Vectorfield` s into one library (one
    compiler run; cached on disk)."""
    from .field import vectorfield_sources
    from .library import compile_fields

    srcs = [vectorfield_sources(v) for v in fields]
    lib = compile_fields([s for pair in srcs for s in pair])
    return [CompiledVectorfield(v.name, v.n, CompiledField(lib, f.name), CompiledField(lib, e.name))
            for v, (f, e) in zip(fields, srcs)]


def with_compiled(fields: Sequence[Any]) -> list[Any]:
    """The fields with their :attr:`~certify.region.flow.Vectorfield.compiled` steps set,
    so :func:`certify.region.flow.advance` makes their steps in C."""
    from dataclasses import replace

    return [replace(v, compiled=c) for v, c in zip(fields, compile_flows(fields))]


def advance(field: CompiledVectorfield, enc: Any, params: Sequence[Any], h: float,
            order: int, min_h: float = 1e-9, max_width: float = math.inf) -> Any:
    """A :class:`certify.region.flow.Advance` of length at most ``h``: the step of the
    variational system over ``enc.box`` and of the centre ``C[:, 0]``, in C.  Raises
    :class:`~certify.region.taylor.StepError` where no step exists down to ``min_h``."""
    from certify.region.flow import Advance
    from certify.region.taylor import StepError

    n = field.n
    min_h = min(min_h, h)  # a step asked shorter than the floor (up to an event) is tried
    # the variational step starts from the box joined with the centre's ball, as
    # certify.region.flow.advance: the mean-value term needs the box step's Jacobian on
    # the segment from the exact point C[:, 0] to the true centre, inside that ball
    p = intervals_of(params)
    start = [b if b.contains(c) else b.union(c) for b, c in zip(enc.box, enc.center)]
    box = intervals_of(start)
    eye = np.eye(n).ravel(order="F")
    vbox = np.concatenate([box, np.stack([eye, eye], axis=1)])
    centre = intervals_of([enc.base[i, 0] for i in range(n)])
    try:
        bs = field.ext.step(vbox, p, h, order, min_h=min_h, max_width=max_width)
        cs = field.f.step(centre, p, bs.h, order, min_h=min_h, max_width=max_width)
        if cs.h != bs.h:
            bs = field.ext.step(vbox, p, cs.h, order, min_h=min_h, max_width=max_width)
    except StepFailed as exc:
        raise StepError(str(exc)) from None
    if cs.h != bs.h:
        raise StepError(f"{field.name}: the centre and box steps ended with different "
                        f"lengths ({cs.h!r}, {bs.h!r})")
    return Advance(enc, cs.ball_step(), bs.ball_step())  # type: ignore[arg-type]
