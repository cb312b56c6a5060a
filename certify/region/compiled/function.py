"""Any CasADi SX function evaluated on intervals in compiled C, called like a ball tape.

:class:`CompiledTape` has the call of :class:`certify.region.tape.Tape`: one sequence of
arb balls per CasADi input in, one list of balls per output back, each ball containing
the compiled interval enclosure of the function over the balls (guards, Lie
derivatives, Jacobians, jumps: the region code's other tapes).  The balls cross into C
as outward double intervals (:func:`~certify.region.compiled.field.intervals_of`).
"""

from __future__ import annotations

import threading
from typing import Any, Sequence

import casadi as ca
import numpy as np

from .codegen import function_source
from .field import CompiledField, balls_of, intervals_of
from .library import compile_fields

__all__ = ["CompiledTape", "compile_tapes"]


class CompiledTape:
    """A compiled SX function with the call of :class:`certify.region.tape.Tape`."""

    def __init__(self, field: CompiledField, f: ca.Function) -> None:
        self.field = field
        self.function = f
        self.name = f.name()
        self.n_in = tuple(f.nnz_in(i) for i in range(f.n_in()))
        self.n_out = tuple(f.nnz_out(i) for i in range(f.n_out()))

    def __call__(self, *inputs: Sequence[Any], zero: Any = None) -> list[list[Any]]:
        """Balls enclosing the outputs over the input balls (``zero`` is accepted for
        the ball tape's signature; series are not evaluated here)."""
        if len(inputs) != len(self.n_in):
            raise ValueError(f"{self.name}: expected {len(self.n_in)} inputs, got {len(inputs)}")
        for i, (v, n) in enumerate(zip(inputs, self.n_in)):
            if len(v) != n:
                raise ValueError(f"{self.name}: input {i} has {len(v)} entries, expected {n}")
        x = (np.concatenate([_intervals(v) for v in inputs]) if sum(self.n_in)
             else np.zeros((0, 2)))
        flat = balls_of(self.field.eval(x))
        out, k = [], 0
        for n in self.n_out:
            out.append(flat[k:k + n])
            k += n
        return out

    def intervals(self, x: Any) -> np.ndarray:
        """``(nout, 2)`` intervals over the concatenated input intervals ``x``."""
        return self.field.eval(x)


#: the intervals of the last few tuple inputs (id -> (the tuple, its intervals)): a set's
#: box is tested by every event's tapes, the model's parameters by every call
_CONVERTED: dict[int, tuple[tuple[Any, ...], np.ndarray]] = {}
_KEEP = 16
_LOCK = threading.Lock()  # a scheduler's worker may run tasks in threads


def _intervals(v: Sequence[Any]) -> np.ndarray:
    """``intervals_of(v)``; a tuple (immutable, and kept alive with its entry so its id
    is not reused) is converted once while it stays among the last :data:`_KEEP`."""
    if not isinstance(v, tuple):
        return intervals_of(v)
    with _LOCK:
        hit = _CONVERTED.get(id(v))
    if hit is not None and hit[0] is v:
        return hit[1]
    out = intervals_of(v)
    out.flags.writeable = False
    with _LOCK:
        if len(_CONVERTED) >= _KEEP:
            _CONVERTED.pop(next(iter(_CONVERTED)))
        _CONVERTED[id(v)] = (v, out)
    return out


def compile_tapes(functions: Sequence[ca.Function], numbered: bool = False
                  ) -> list[CompiledTape]:
    """Compile SX functions (one library, cached) into :class:`CompiledTape` s;
    ``numbered``: each one's C name is prefixed with its index, so functions whose names
    clash (a user's mode and guard names) still get one each."""
    from .field import _cname

    srcs = [function_source(f, f"t{i}_{_cname(f.name())}" if numbered else _cname(f.name()))
            for i, f in enumerate(functions)]
    lib = compile_fields(srcs)
    return [CompiledTape(CompiledField(lib, s.name), f) for s, f in zip(srcs, functions)]
