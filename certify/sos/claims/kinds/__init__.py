"""The condition kinds of a certificate, one small registered class each (:mod:`.base`).

Importing this package registers the five kinds, in the order :data:`KINDS` lists them
(the order claims are tabulated in); :mod:`..conditions` tabulates what each claims.

A new kind is a module here defining a :class:`Kind` subclass decorated with
:func:`register`, imported below (the two claims about one mode's function,
positivity and decrease, share :mod:`.mode_function`).
"""

# isort: off
# registered in the order claims are listed (the order of KINDS)
from . import mode_function  # noqa: F401  (positivity, then decrease)
from . import jump  # noqa: F401
from . import leave  # noqa: F401
from . import bound  # noqa: F401
# isort: on
from .base import (
    REGISTRY,
    BadRecord,
    Ball,
    Condition,
    Factor,
    FunctionOf,
    Kind,
    kind,
    mode_sets,
    register,
    squared_norm,
)
from .bound import bound_constraint
from .mode_function import ModeFunctionKind

#: the registered kinds' names (the words certificates store)
KINDS: tuple[str, ...] = tuple(REGISTRY)

__all__ = ["Ball", "BadRecord", "Condition", "Factor", "FunctionOf", "KINDS", "Kind",
           "ModeFunctionKind", "REGISTRY", "bound_constraint", "kind", "mode_sets", "register",
           "squared_norm"]
