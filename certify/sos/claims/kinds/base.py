"""What every condition kind answers, and the registry the kinds enter by name.

A kind is a small stateless class: one instance per kind, registered under the word
that certificates store in ``condition.kind``.  It knows the claim it states (its text,
its id), the polynomial identity that proves it (``base`` and the multiplier slots), how
a point or an equilibrium refutes it (searched by the certifier, re-checked by the
verifier), which of a condition's fields are its own and which are forbidden, and
which functions make it vacuous when constant.  Adding a kind is one new module
registered with :func:`register`; nothing else dispatches on the word.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Callable, ClassVar, Sequence, TypeVar

from ...hybrid.system import PolySystem
from ...poly.affine import Affine
from ...poly.polynomial import Poly, to_fraction

if TYPE_CHECKING:
    import numpy as np

FunctionOf = Callable[[str, str], Affine]  # (function name, mode) -> V


class BadRecord(Exception):
    """A record that does not prove what it claims (the message says why)."""


@dataclass(frozen=True)
class Factor:
    """A multiplier slot: ``kind`` ``sos`` (sign-definite) or ``free``, times ``times``."""

    name: str
    kind: str
    times: Poly


def squared_norm(nvars: int) -> Poly:
    """``|x|^2 = sum_i x_i^2`` in ``nvars`` variables."""
    return sum((x * x for x in Poly.variables(nvars)), Poly.zero(nvars))


class Kind:
    """One kind of condition: its claim, its identity, its refutation, its fields.

    The defaults describe a claim ``base(x) >= 0`` on a mode's sets, refuted by a
    rational point of the sets where ``base < 0``; a kind overrides what differs.
    """

    name: ClassVar[str] = ""
    #: may search its own function (``leave``: the exit function ``W``)
    own_function: ClassVar[bool] = False
    #: the cheap counterexample pass runs before the SOS program
    falsify_first: ClassVar[bool] = True
    #: the optional fields of a condition that this kind's claim reads (:data:`OPTIONAL`);
    #: any other one set is rejected, since the claim would not depend on it
    fields: ClassVar[frozenset[str]] = frozenset()
    #: the claim reads its mode's flow (a cache key holds the flow only then)
    reads_flow: ClassVar[bool] = True

    # -- the claim ------------------------------------------------------------------------------
    def validate(self, cond: Condition) -> None:
        """Raise ``ValueError`` unless the kind's own fields are given and valid."""

    def check_fields(self, cond: Condition) -> None:
        """Raise ``ValueError`` naming a field that is set but not read by this kind (a
        ``rate`` on a jump, a ``level`` on positivity): the file would show a margin or a
        set that the proof never used."""
        foreign = [f for f, default in OPTIONAL.items()
                   if f not in self.fields and getattr(cond, f) != default]
        if foreign:
            own = ", ".join(sorted(self.fields)) or "none"
            shown = ", ".join(f"{f}={_shown(getattr(cond, f))}" for f in foreign)
            raise ValueError(f"a {self.name} condition does not use {shown} (its claim "
                             f"does not depend on it; the optional fields of {self.name}: "
                             f"{own})")

    def where(self, cond: Condition) -> str:
        """Where the claim is made, as its id says it (a mode; a guard for ``jump``)."""
        return cond.mode

    def id(self, cond: Condition) -> str:
        """The claim's id, ``kind:function:where``, unique within a certificate."""
        return f"{self.name}:{cond.function}:{self.where(cond)}"

    def claim(self, cond: Condition, on: str) -> str:
        """The claim in words (``on``: the set phrase, ``on D[m] cap C`` or ``for all x``)."""
        raise NotImplementedError

    def column(self, cond: Condition) -> str:
        """The column of a per-mode table of verdicts (:meth:`merge` fills it)."""
        return f"{self.name} {cond.function}"

    def merge(self, cond: Condition, previous: str | None, status: str) -> str:
        """The table cell after adding ``status`` to ``previous`` (one claim: itself)."""
        return status

    # -- the identity ---------------------------------------------------------------------------
    def base(self, cond: Condition, system: PolySystem, fn: FunctionOf) -> Affine:
        """The polynomial claimed ``>= 0`` on the claim's set."""
        raise NotImplementedError

    def set_mode(self, cond: Condition, system: PolySystem) -> str:
        """The mode whose domain and constraints bound the claim's set."""
        return cond.mode

    def data_modes(self, cond: Condition, system: PolySystem) -> list[str]:
        """The modes whose data (flow, sets) and functions the claim reads (what its
        cache key holds, :mod:`certify.sos.cache.store`)."""
        return list(dict.fromkeys([cond.mode, self.set_mode(cond, system)]))

    def own_constraint(self, cond: Condition) -> str:
        """A constraint the claim is about, so left out of the set it assumes."""
        return ""

    def extra_factors(self, cond: Condition, system: PolySystem, fn: FunctionOf | None
                      ) -> list[Factor]:
        """Multiplier slots beyond the mode's sets (guard, ball, sublevel set)."""
        return []

    def constant_modes(self, cond: Condition, system: PolySystem) -> list[str]:
        """Modes where a constant function makes the claim vacuous (none: never)."""
        return []

    def check_references(self, cond: Condition, system: PolySystem) -> None:
        """Raise unless the names the claim uses exist (foreign fields: :meth:`check_fields`)."""
        system.mode(cond.mode)

    # -- the refutation -------------------------------------------------------------------------
    def refute(self, cond: Condition, system: PolySystem, base: Affine, fn: FunctionOf,
               box: np.ndarray | None, polish: int) -> dict[str, object] | None:
        """An exact counterexample record (``kind``, ``point``, ``value``), or ``None``.

        A point of the claim's sets where ``base < 0``: inside the inequality slots
        (``sos`` multipliers) and on the surface of a ``free`` one (a jump's guard
        ``g = 0``); a base with unknowns (a searched function) has none to find.
        """
        from ...search.falsify import find_violation

        if base.variables():
            return None
        objective = base.evaluate({})
        slots = mode_sets(cond, system) + self.extra_factors(cond, system, fn)
        sets = [f.times for f in slots if f.kind == "sos"]
        surface = next((f.times for f in slots if f.kind == "free"), None)
        pt = find_violation(objective, sets, box, polish=polish, equality=surface)
        if pt is None:
            return None
        return {"kind": "point", "point": [str(v) for v in pt],
                "value": str(objective.evaluate(pt))}

    def check_refutation(self, cond: Condition, cex: dict[str, object],
                         pt: Sequence[Fraction], system: PolySystem, fn: FunctionOf) -> None:
        """Raise :class:`BadRecord` unless ``cex`` (at ``pt``, inside the mode's sets)
        refutes the claim exactly."""
        if cex.get("kind") != "point":
            raise BadRecord(f"a {self.name} condition is refuted by a point")
        for slot in self.extra_factors(cond, system, fn):  # a bound's sublevel set
            if slot.kind == "sos" and slot.times.evaluate(pt) < 0:
                raise BadRecord(f"counterexample is outside the {SET_WORDS[slot.name]}")
        value = self.base(cond, system, fn).evaluate({}).evaluate(pt)
        if value >= 0:
            raise BadRecord(f"not a counterexample: the quantity is {value} >= 0")
        if "value" not in cex:
            raise BadRecord(f"counterexample.value is missing: a refuting point states the "
                            f"quantity there as an exact 'p/q' (here {value})")
        if Fraction(str(cex["value"])) != value:
            raise BadRecord(f"the stored value differs from the quantity at the point ({value})")


#: a condition's optional fields and their unset values (``on_domain`` and ``valid``, the
#: mode's sets, are read by every kind)
OPTIONAL: dict[str, object] = {"guard": "", "rate": Fraction(0), "eps": Fraction(0),
                               "ball": None, "level": None, "constraint": None,
                               "constraint_name": ""}


def _shown(value: object) -> str:
    text = str(value.to_json()) if hasattr(value, "to_json") else str(value)
    return text if len(text) <= 40 else text[:37] + "..."


#: how a refutation's message names the set of an extra slot
SET_WORDS = {"level": "sublevel set", "ball": "ball B"}


def mode_sets(cond: Condition, system: PolySystem) -> list[Factor]:
    """The slots of the mode's sets the claim assumes: the domain's ``h_j`` (if
    ``on_domain``) and the constraints ``c_k`` (if ``valid``; not the one it is about)."""
    rule = cond.rule
    out: list[Factor] = []
    if not (cond.on_domain or cond.valid):
        return out
    m = system.mode(rule.set_mode(cond, system))
    if cond.on_domain:
        out += [Factor(f"domain:{name}", "sos", h) for name, h in zip(m.domain_names, m.domain)]
    if cond.valid:
        own = rule.own_constraint(cond)
        out += [Factor(f"constraint:{name}", "sos", c)
                for name, c in zip(m.constraint_names, m.constraints) if name != own]
    return out


REGISTRY: dict[str, Kind] = {}
K = TypeVar("K", bound=type[Kind])


def register(cls: K) -> K:
    """Class decorator: enter one instance of ``cls`` in :data:`REGISTRY` under its name."""
    if not cls.name or cls.name in REGISTRY:
        raise ValueError(f"a condition kind needs a new name, got {cls.name!r}")
    REGISTRY[cls.name] = cls()
    return cls


def kind(name: str) -> Kind:
    """The registered kind called ``name``; ``ValueError`` naming the known ones."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"kind must be one of {', '.join(REGISTRY)}, got {name!r}") from None


# -- the data of a claim ---------------------------------------------------------------------
@dataclass(frozen=True)
class Ball:
    """``B = {x : sum_i ((x_i - c_i) / s_i)^2 <= 1}`` (an axis-aligned ellipsoid)."""

    center: tuple[Fraction, ...]
    scale: tuple[Fraction, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", tuple(to_fraction(c) for c in self.center))
        object.__setattr__(self, "scale", tuple(to_fraction(s) for s in self.scale))
        if len(self.center) != len(self.scale):
            raise ValueError("ball center and scale must have the same length")
        if any(s <= 0 for s in self.scale):
            raise ValueError(f"ball scales must be > 0, got {self.scale}")

    def poly(self) -> Poly:
        n = len(self.center)
        xs = Poly.variables(n)
        total = Poly.const(n, 1)
        for x, c, s in zip(xs, self.center, self.scale):
            total = total - ((x - c).scale(1 / s)) ** 2
        return total

    def to_json(self) -> dict[str, list[str]]:
        return {"center": [str(c) for c in self.center], "scale": [str(s) for s in self.scale]}


@dataclass(frozen=True)
class Condition:
    """One claim to certify.

    Parameters
    ----------
    kind : {"positivity", "decrease", "jump", "leave", "bound"}
    function : str
        Name of the Lyapunov function (family with one polynomial per mode), or of the
        exit function ``W`` for ``leave``.
    mode : str
        The mode (the guard's source for ``jump``).
    guard : str
        ``jump`` only.
    rate, eps : Fraction
        Margins (``>= 0``), part of the claim, so checked exactly.
    on_domain : bool
        Restrict to the mode's domain (S-procedure); ``False``: globally.
    valid : bool
        Restrict further to where the mode's constraints hold (``c_k >= 0``: the part of
        the domain where the model is physically valid).
    ball : Ball, optional
        ``leave``: the bounded set ``B``.
    level : Fraction, optional
        ``bound``: the sublevel ``V_m <= level``.
    constraint : Poly, optional
        ``bound``: the polynomial claimed ``>= 0``; ``constraint_name`` names it.
    """

    kind: str
    function: str
    mode: str
    guard: str = ""
    rate: Fraction = Fraction(0)
    eps: Fraction = Fraction(0)
    on_domain: bool = True
    valid: bool = False
    ball: Ball | None = None
    level: Fraction | None = None
    constraint: Poly | None = None
    constraint_name: str = ""

    def __post_init__(self) -> None:
        kind(self.kind)  # ValueError naming the known kinds
        for name in ("rate", "eps"):
            v = to_fraction(getattr(self, name))
            if v < 0:
                raise ValueError(f"{name} must be >= 0, got {v}")
            object.__setattr__(self, name, v)
        self.rule.check_fields(self)
        self.rule.validate(self)

    @property
    def rule(self) -> Kind:
        """The registered :class:`Kind` of this condition (what ``kind`` names)."""
        return kind(self.kind)

    @property
    def id(self) -> str:
        return self.rule.id(self)

    def claim(self, names: Sequence[str] | None = None) -> str:
        on = f"on D[{self.mode}]" if self.on_domain else "for all x"
        if self.valid:
            on += " cap C (constraints)"
        return self.rule.claim(self, on)

    def to_json(self) -> dict[str, object]:
        return {
            "kind": self.kind, "function": self.function, "mode": self.mode,
            "guard": self.guard, "rate": str(self.rate), "eps": str(self.eps),
            "on_domain": self.on_domain, "valid": self.valid,
            "ball": None if self.ball is None else self.ball.to_json(),
            "level": None if self.level is None else str(self.level),
            "constraint": None if self.constraint is None else self.constraint.to_json(),
            "constraint_name": self.constraint_name,
        }

    @staticmethod
    def from_json(data: dict[str, object], nvars: int) -> "Condition":
        """Read :meth:`to_json` output; a flag must be a JSON boolean (``"false"`` is not)."""
        flags = {}
        for name in ("on_domain", "valid"):
            flag = data[name]
            if not isinstance(flag, bool):
                raise ValueError(f"{name} must be a boolean, got {flag!r}")
            flags[name] = flag
        ball = data["ball"]
        cons = data["constraint"]
        level = data["level"]
        return Condition(
            kind=str(data["kind"]), function=str(data["function"]), mode=str(data["mode"]),
            guard=str(data["guard"]), rate=to_fraction(str(data["rate"])),
            eps=to_fraction(str(data["eps"])), **flags,
            ball=None if ball is None else Ball(tuple(ball["center"]),  # type: ignore[index]
                                                tuple(ball["scale"])),  # type: ignore[index]
            level=None if level is None else to_fraction(str(level)),
            constraint=None if cons is None else Poly.from_json(nvars, cons),  # type: ignore[arg-type]
            constraint_name=str(data["constraint_name"]),
        )
