"""Models: the protocol (:class:`ModelSpec`), the loader and the zoo.

A model is a callable returning a :class:`ModelSpec`; ``symhop <command> --model NAME``
loads one from the zoo (:data:`REGISTRY`) or by reference (``package.module:build``,
``path/to/file.py:build``).  See ``docs/models.md``.
"""

from .registry import DEFAULT_MODEL, REGISTRY, ModelSource, load_model, model_names
from .spec import (
    InitialState,
    ModelError,
    ModelSpec,
    Parameter,
    ReturnSection,
    StartFamily,
    StateDefaults,
    Subsystem,
)

__all__ = [
    "DEFAULT_MODEL", "REGISTRY", "InitialState", "ModelError", "ModelSource", "ModelSpec",
    "Parameter", "ReturnSection", "StartFamily", "StateDefaults", "Subsystem", "load_model",
    "model_names",
]
