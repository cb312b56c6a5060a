"""Loading a model by name (the zoo) or by reference (``package.module:build`` or
``path/to/file.py:build``).

:func:`load_model` calls the builder with the options it was given (only those: a
builder that does not take ``kinematics`` is told so by name), applies the parameter
overrides with :meth:`ModelSpec.with_params` and records the :class:`ModelSource`, so
the spec can travel to worker processes by reference.  Every failure is a
:class:`ModelError` with one line that names the model and what is wrong.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from types import ModuleType
from typing import Any, Callable, Mapping

from ..io import read_bounded
from .spec import ModelError, ModelSpec


@dataclass(frozen=True)
class ModelSource:
    """Where a spec came from: the builder (``package.module:build`` or
    ``path/file.py:build``), its options and the parameter overrides applied."""

    target: str
    options: tuple[tuple[str, Any], ...] = ()
    overrides: tuple[tuple[str, float], ...] = ()

    def with_overrides(self, overrides: Mapping[str, float]) -> "ModelSource":
        """This source with ``overrides`` added to its own."""
        merged = {**dict(self.overrides), **{k: float(v) for k, v in overrides.items()}}
        return replace(self, overrides=tuple(sorted(merged.items())))

    def rebuild(self) -> ModelSpec:
        """The spec this source describes, built once per process (workers reuse it); a
        spec with a source pickles as this call."""
        hit = _REBUILT.get(self)
        if hit is None:
            hit = _REBUILT[self] = load_model(self.target, dict(self.options),
                                              dict(self.overrides))
        return hit


_REBUILT: dict[ModelSource, ModelSpec] = {}

#: The zoo: name -> builder reference.  The hopper is the default model.
REGISTRY: dict[str, str] = {
    "hopper": "symhop.models.hopper:build",
    "bouncing_ball": "symhop.models.bouncing_ball:build",
    "rimless_wheel": "symhop.models.rimless_wheel:build",
    "compass_gait": "symhop.models.compass_gait:build",
    "slip": "symhop.models.slip:build",
    "van_der_pol": "symhop.models.van_der_pol:build",
}
DEFAULT_MODEL = "hopper"


def model_names() -> tuple[str, ...]:
    """The names of the zoo (the keys of :data:`REGISTRY`)."""
    return tuple(REGISTRY)


#: the largest model file imported
MAX_MODEL_BYTES = 16 * 2**20


def outside_registry(target: str) -> bool:
    """Whether the loader reference ``target`` is code outside the model registry (a
    module or a file the reference names), not a zoo name or a zoo builder."""
    return target not in set(REGISTRY) | set(REGISTRY.values())


def check_trusted(target: str, trust_model: bool) -> None:
    """The one rule of verification for the code a certificate names: a ``target``
    outside the model registry is imported only with ``trust_model`` (``symhop verify
    --trust-model``); else :class:`ModelError` naming the option."""
    if outside_registry(target) and not trust_model:
        raise ModelError(f"its model {target!r} is code outside the model registry "
                         f"({', '.join(sorted(REGISTRY))}); verification imports code a "
                         "file names only when asked: `symhop verify --trust-model` if you "
                         "trust that file")


def _what_failed(exc: BaseException) -> str:
    """One line for an exception of a user's code; ``sys.exit`` is an error too (it
    made symhop exit 0 silently)."""
    if isinstance(exc, SystemExit):
        return f"it called sys.exit({exc.code!r}) (a model file must define, not exit)"
    return f"{type(exc).__name__}: {exc}"


def _import_file(path: Path) -> ModuleType:
    """Import ``path`` as a module named after its absolute path (so two files called
    ``model.py`` do not collide, and a worker importing it again gets the same name)."""
    key = "symhop_user_model_" + hashlib.sha1(str(path).encode()).hexdigest()[:12]
    if key in sys.modules:
        return sys.modules[key]
    spec = importlib.util.spec_from_file_location(key, path)
    if spec is None or spec.loader is None:
        raise ModelError(f"--model: cannot import {str(path)!r} as a Python file")
    module = importlib.util.module_from_spec(spec)
    sys.modules[key] = module
    try:
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as exc:  # a user's file may raise anything, or exit
        del sys.modules[key]
        raise ModelError(f"--model: importing {str(path)!r} failed: "
                         f"{_what_failed(exc)}") from None
    return module


def resolve(ref: str) -> tuple[str, Callable[..., Any]]:
    """``(target, builder)`` for a registry name or a ``module:callable`` reference;
    the target of a file is its absolute path (workers import it again)."""
    target = REGISTRY.get(ref, ref)
    where, sep, attr = target.rpartition(":")
    if not sep or not where or not attr:
        raise ModelError(f"--model: unknown model {ref!r}; the zoo has "
                         f"{', '.join(REGISTRY)}, or give package.module:build or "
                         "path/to/file.py:build")
    if where.endswith(".py") or "/" in where or "\\" in where:
        path = Path(where).expanduser().resolve()
        try:  # a regular file of a sane size: a folder or a FIFO says what it is
            read_bounded(path, "model file", MAX_MODEL_BYTES)
        except OSError as exc:
            raise ModelError(f"--model: {str(exc).replace(str(path), repr(where), 1)}"
                             ) from None
        module = _import_file(path)
        target = f"{path}:{attr}"
    else:
        try:
            module = importlib.import_module(where)
        except ImportError as exc:
            raise ModelError(f"--model: cannot import module {where!r}: {exc}") from None
    fn = getattr(module, attr, None)
    if fn is None:
        raise ModelError(f"--model: {where!r} has no callable {attr!r}")
    if not callable(fn):
        raise ModelError(f"--model: {where}:{attr} is a {type(fn).__name__}, not a callable")
    return target, fn


def _check_options(ref: str, fn: Callable[..., Any], options: Mapping[str, Any]) -> None:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return
    params = sig.parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return
    accepted = [p.name for p in params
                if p.kind in (inspect.Parameter.KEYWORD_ONLY,
                              inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    for name in options:
        if name not in accepted:
            raise ModelError(f"model {ref!r} takes no option {name!r} (it takes: "
                             f"{', '.join(accepted) or 'no options'})")


def load_model(ref: str = DEFAULT_MODEL, options: Mapping[str, Any] | None = None,
               overrides: Mapping[str, float] | None = None) -> ModelSpec:
    """Build the model ``ref`` with ``options`` and parameter ``overrides``.

    Parameters
    ----------
    ref : str
        A zoo name (:data:`REGISTRY`), ``package.module:build`` or ``path/file.py:build``.
    options : mapping, optional
        Keyword arguments of the builder (``controller``, the hopper's ``kinematics``
        and ``psi``); only those given are passed.
    overrides : mapping, optional
        Parameter values by name, checked against each parameter's range.
    """
    options = dict(options or {})
    overrides = {k: float(v) for k, v in (overrides or {}).items()}
    target, fn = resolve(ref)
    _check_options(ref, fn, options)
    try:
        spec = fn(**options)
    except ModelError:
        raise
    except ValueError as exc:  # HybridSystemError and friends already name the culprit
        raise ModelError(f"model {ref!r}: {exc}") from None
    except (Exception, SystemExit) as exc:  # a user's builder may raise anything, or exit
        raise ModelError(f"model {ref!r}: build failed: {_what_failed(exc)}") from None
    if not isinstance(spec, ModelSpec):
        raise ModelError(f"model {ref!r}: the builder returned a {type(spec).__name__}, not a "
                         "ModelSpec")
    spec = spec.with_params(overrides)
    source = ModelSource(target, tuple(sorted(options.items())), tuple(sorted(overrides.items())))
    return replace(spec, source=source)
