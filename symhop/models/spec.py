"""The model protocol: a model is a callable returning a frozen, picklable :class:`ModelSpec`.

A spec is everything the generic tools need to run a hybrid system without knowing
what it is: the :class:`~symhop.hybrid.HybridSystem` (modes carry their energies,
contact sets and labels as typed fields), its parameters with units and accepted
ranges, an initial-state builder, the named controllers the model offers, the
Poincare section of its return map, and the engine settings workers need.

What the analyses ask of a model, they ask here, the same for the hopper and a user's
model: the section (:meth:`ModelSpec.the_section`, with the chart's eliminated state and
its name, the hopper's ``apex``) and its observer (:meth:`ModelSpec.section_observer`),
Newton's seed (:meth:`ModelSpec.seed`), the invariant subsystems whose cycles are
analysed too (:class:`Subsystem`), the families of starting states a basin samples or a
region proof chains into its core (:class:`StartFamily`), what a simulation
watches (:meth:`ModelSpec.observers`: the section, and the hopper's validity limits),
and, for a system with named unilateral contacts, what its region proof needs
(:meth:`ModelSpec.contact_region`).

Pickling.  A spec pickles *by value* (its CasADi functions serialise), unless it was
loaded through :func:`symhop.models.load_model`, which records its
:class:`ModelSource` (where the builder is, its options and parameter overrides): then
it travels *by reference* and a worker process rebuilds it once, so a sweep of 2000
tasks does not ship 2000 copies of a 2 MB hybrid system.  :meth:`ModelSpec.check_picklable`
still pickles it by value once, so a spec that could not travel (a lambda as its
initial-state builder, say) is refused before a parallel run starts.
"""

from __future__ import annotations

import math
import pickle
from dataclasses import dataclass, field, fields, replace
from typing import Any, Callable, Mapping, Protocol

import numpy as np

from ..engine.observers import Observer, state_observer
from ..hybrid import HybridSystem
from .contacts import ContactRegionParts
from .parts import ReturnSection, StartFamily, Subsystem

__all__ = ["InitialState", "ModelError", "ModelSpec", "Parameter", "ReturnSection", "Source",
           "StartFamily", "StateDefaults", "Subsystem"]


class ModelError(ValueError):
    """A model cannot be loaded or its spec is inconsistent; the message names the culprit."""


class Source(Protocol):
    """Where a spec came from (the loader's :class:`~symhop.models.registry.ModelSource`):
    it rebuilds the spec in a worker and records the builder, its options and the
    parameter overrides.  The spec needs only these, so this module does not import
    the loader (no import circle)."""

    @property
    def target(self) -> str: ...  # the builder: package.module:build or file.py:build

    @property
    def options(self) -> tuple[tuple[str, Any], ...]: ...

    @property
    def overrides(self) -> tuple[tuple[str, float], ...]: ...

    def rebuild(self) -> "ModelSpec": ...

    def with_overrides(self, overrides: Mapping[str, float]) -> "Source": ...


@dataclass(frozen=True)
class Parameter:
    """One model parameter: default, unit and accepted range ``low < value <= high``.

    ``low_open`` / ``high_open`` say whether the ends are excluded.
    """

    name: str
    default: float
    unit: str = ""
    low: float = -math.inf
    high: float = math.inf
    note: str = ""
    low_open: bool = False
    high_open: bool = False

    def check(self, value: float) -> float:
        """``value`` as a float, or :class:`ModelError` naming the range."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ModelError(f"parameter {self.name!r} must be a number, got {value!r}")
        v = float(value)
        ok = math.isfinite(v) and (v > self.low if self.low_open else v >= self.low)
        ok = ok and (v < self.high if self.high_open else v <= self.high)
        if not ok:
            raise ModelError(f"parameter {self.name!r} = {value!r} is outside its accepted "
                             f"range {self.range_text()}")
        return v

    def range_text(self) -> str:
        left = "(" if self.low_open else "["
        right = ")" if self.high_open else "]"
        unit = f" [{self.unit}]" if self.unit else ""
        return f"{left}{self.low:g}, {self.high:g}{right}{unit}"


class InitialState(Protocol):
    """An initial-state builder: named values (``--init NAME=VALUE``) -> state vector."""

    @property
    def keys(self) -> tuple[str, ...]: ...

    def __call__(self, values: Mapping[str, float]) -> np.ndarray: ...


@dataclass(frozen=True)
class StateDefaults:
    """The simplest builder: a default state whose components are set by name."""

    names: tuple[str, ...]
    values: tuple[float, ...]

    @property
    def keys(self) -> tuple[str, ...]:
        return self.names

    def __call__(self, values: Mapping[str, float]) -> np.ndarray:
        x = np.array(self.values, dtype=float)
        for k, v in values.items():
            if k not in self.names:
                raise ModelError(f"initial state: unknown name {k!r}; accepted: "
                                 f"{', '.join(self.names)}")
            x[self.names.index(k)] = float(v)
        return x


@dataclass(frozen=True)
class ModelSpec:
    """A model, as the generic commands see it (see the module docstring).

    Parameters
    ----------
    name : str
        Short name (the registry key for zoo models).
    system : HybridSystem
        Its ``params`` are the current parameter values.
    parameters : tuple of Parameter
        One per ``system.param_names``, same order.
    initial : InitialState
        Builds ``x0`` from named values; ``initial({})`` is the default start.
    section : ReturnSection or None
        The return map's section; ``None`` if the model has no periodic orbit to study.
    controllers : tuple of str
        The named controllers the builder accepts (``controller=`` option).
    controller : str
        The one this spec was built with.
    options : tuple of (str, value)
        The model options this spec was built with (the hopper: kinematics, psi).
    polynomial : bool
        The closed loop, guards, resets and energies are polynomial (``symhop certify``).
    step : float or None
        ``None`` (default, every model of the zoo): the engine's adaptive steps
        (:data:`symhop.engine.DEFAULT`); a number: a fixed step [s] for simulations and
        return maps, only for a model that needs one (the commands say so in their
        output, and refuse ``--rtol``/``--atol``, which a fixed step cannot use).
    t_end : float
        Default simulated time [s].
    description : str
    references : tuple of str
        Where its known answers come from.
    subsystems : tuple of Subsystem
        Invariant subsystems whose cycles ``symhop orbit`` analyses too.
    starts : tuple of StartFamily
        Families of starting states (``symhop sweep basin``; a region proof's drops).
    source : ModelSource or None
        Set by the loader (see the module docstring); not part of equality.
    """

    name: str
    system: HybridSystem
    parameters: tuple[Parameter, ...]
    initial: InitialState
    section: ReturnSection | None = None
    controllers: tuple[str, ...] = ("none",)
    controller: str = "none"
    options: tuple[tuple[str, Any], ...] = ()
    polynomial: bool = False
    step: float | None = None
    t_end: float = 5.0
    description: str = ""
    references: tuple[str, ...] = ()
    subsystems: tuple[Subsystem, ...] = ()
    starts: tuple[StartFamily, ...] = ()
    source: Source | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        where = f"model {self.name!r}"
        if not isinstance(self.system, HybridSystem):
            raise ModelError(f"{where}: system must be a HybridSystem, "
                             f"got {type(self.system).__name__}")
        names = tuple(p.name for p in self.parameters)
        if names != self.system.param_names:
            raise ModelError(f"{where}: parameters {names} do not match the system's "
                             f"param_names {self.system.param_names}")
        for par, value in zip(self.parameters, self.system.params):
            par.check(float(value))
        if self.controller not in self.controllers:
            raise ModelError(f"{where}: controller {self.controller!r} is not one of "
                             f"{', '.join(self.controllers)}")
        if self.step is not None and not (math.isfinite(self.step) and self.step > 0):
            raise ModelError(f"{where}: step must be None (adaptive) or a finite number > 0, "
                             f"got {self.step}")
        if not (math.isfinite(self.t_end) and self.t_end >= (self.step or 0.0) and self.t_end > 0):
            raise ModelError(f"{where}: t_end must be finite, > 0 and >= step, got {self.t_end}")
        if not callable(self.initial):
            raise ModelError(f"{where}: initial must be callable (an initial-state builder)")
        self._check_state(self.initial({}), "initial({})")
        if self.section is not None:
            self._check_section(self.section)
        for sub in self.subsystems:
            for st in sub.states:
                if st not in self.system.state_names:
                    raise ModelError(f"{where} subsystem {sub.name!r}: {st!r} is not a state")
        for fam in self.starts:
            keys = tuple(self.initial.keys)
            for k in (*fam.axes, *(k for k, _ in fam.base)):
                if k not in keys:
                    raise ModelError(f"{where} start family {fam.name!r}: {k!r} is not a "
                                     f"key of the initial-state builder ({', '.join(keys)})")
            if fam.lost is not None and fam.lost[0] not in self.system.state_names:
                raise ModelError(f"{where} start family {fam.name!r}: lost rule state "
                                 f"{fam.lost[0]!r} is not a state")

    def _check_state(self, x: Any, what: str) -> None:
        arr = np.asarray(x, dtype=float).reshape(-1)
        if arr.size != self.system.nx or not np.all(np.isfinite(arr)):
            raise ModelError(f"model {self.name!r}: {what} must be {self.system.nx} finite "
                             f"numbers ({', '.join(self.system.state_names)}), got "
                             f"{np.asarray(x).tolist()}")

    def _check_section(self, s: ReturnSection) -> None:
        where = f"model {self.name!r} section"
        states = self.system.state_names
        for what, name in (("state", s.state), ("eliminate", s.eliminate)):
            if name is not None and name not in states:
                raise ModelError(f"{where}: {what} {name!r} is not a state "
                                 f"({', '.join(states)})")
        if s.direction not in ("falling", "rising"):
            raise ModelError(f"{where}: direction must be 'falling' or 'rising', "
                             f"got {s.direction!r}")
        known = {m.name for m in self.system.modes}
        for m in s.modes or ():
            if m not in known:
                raise ModelError(f"{where}: mode {m!r} does not exist")
        self._check_state(s.guess, "section guess")

    # -- values ---------------------------------------------------------------------
    def param(self, name: str) -> float:
        """The current value of parameter ``name``."""
        if name not in self.system.param_names:
            raise ModelError(f"model {self.name!r} has no parameter {name!r}; known: "
                             f"{', '.join(self.system.param_names) or 'none'}")
        return float(self.system.params[self.system.param_names.index(name)])

    def with_params(self, overrides: Mapping[str, float]) -> "ModelSpec":
        """A copy with ``overrides`` applied, each checked against its range."""
        if not overrides:
            return self
        p = self.system.params.copy()
        by_name = {par.name: par for par in self.parameters}
        for name, value in overrides.items():
            if name not in by_name:
                raise ModelError(f"unknown parameter {name!r} of model {self.name!r}; known: "
                                 f"{', '.join(by_name) or 'none'}")
            p[self.system.param_names.index(name)] = by_name[name].check(value)
        return replace(self, system=replace(self.system, params=p),
                       source=self.source_with(overrides))

    def source_with(self, overrides: Mapping[str, float]) -> Source | None:
        """The source of this spec with ``overrides`` added (``None`` if it has none)."""
        return None if self.source is None else self.source.with_overrides(overrides)

    def initial_state(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """``initial(values)``, checked."""
        x = np.asarray(self.initial(dict(values or {})), dtype=float).reshape(-1)
        self._check_state(x, "the initial state")
        return x

    # -- what the analyses ask of a model ---------------------------------------------
    def the_section(self) -> ReturnSection:
        """The section, or :class:`ModelError` naming the model that has none."""
        if self.section is None:
            raise ModelError(f"model {self.name!r} defines no return-map section")
        return self.section

    def seed(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """Newton's start for the cycle: the section's guess, or with ``values`` the
        initial state they build (the hopper's ``{"height": 3.5}``: a level drop)."""
        if values:
            return self.initial_state(values)
        return np.asarray(self.the_section().guess, dtype=float)

    def section_observer(self, *, terminal: bool = False) -> Observer:
        """The section as an engine observer (located on the dense output like an
        event): its crossings in a simulation are the points of the return map (the
        hopper's apexes)."""
        s = self.the_section()
        return state_observer(self.system.state_names, s.state, s.value,
                              direction=s.direction, modes=s.modes, terminal=terminal,
                              npar=self.system.npar, name=s.name or "section")

    def observers(self) -> tuple[Observer, ...]:
        """What ``symhop simulate`` watches along a run of this model: its section
        (if any); a model adds the limits of its validity (the hopper's small-angle
        range)."""
        return () if self.section is None else (self.section_observer(),)

    def contact_region(self) -> ContactRegionParts | None:
        """What a region proof of the return map of a system with named unilateral
        contacts needs of this model (:class:`~symhop.models.contacts.ContactRegionParts`:
        its contact physics, flight section, starting sets, default settings), or
        ``None`` (the default: the proof treats the model's events as sections); the
        hopper supplies its legs.  :class:`ModelError` when the model cannot."""
        return None

    def start_family(self, name: str | None = None) -> StartFamily:
        """The start family ``name`` (default: the first), or :class:`ModelError`."""
        if not self.starts:
            raise ModelError(f"model {self.name!r} defines no family of starting states "
                             "(a basin needs one)")
        if name is None:
            return self.starts[0]
        for fam in self.starts:
            if fam.name == name:
                return fam
        raise ModelError(f"model {self.name!r} has no start family {name!r}; known: "
                         f"{', '.join(f.name for f in self.starts)}")

    # -- pickling -------------------------------------------------------------------
    def __reduce__(self) -> tuple[Any, ...]:
        if self.source is not None:  # by reference: the source rebuilds it (registry)
            return (type(self.source).rebuild, (self.source,))
        return self._by_value()

    def _by_value(self) -> tuple[Any, ...]:
        return (_construct, (type(self), {f.name: getattr(self, f.name) for f in fields(self)}))

    def check_picklable(self) -> None:
        """Pickle the fields of the protocol by value once; :class:`ModelError` if one
        cannot travel to a worker (the reason names the field).  By value, because a
        remote (Dask) worker may not have the builder's file; fields a subclass adds
        and derives from these (the hopper's symbolic model) are not checked."""
        for f in fields(ModelSpec):
            try:
                pickle.dumps(getattr(self, f.name))
            except Exception as exc:  # pickling raises many types (PicklingError, TypeError)
                raise ModelError(f"model {self.name!r} is not picklable, so it cannot run on "
                                 f"parallel workers: field {f.name!r}: {exc} (use module-"
                                 "level functions and dataclasses, or --workers 1)") from None


def _construct(cls: type, kwargs: dict[str, Any]) -> ModelSpec:
    return cls(**kwargs)


BuildFunction = Callable[..., ModelSpec]
