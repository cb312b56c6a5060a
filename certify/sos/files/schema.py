"""The certificate file's declared schema, and a strict parser that reports every violation.

A certificate is read in two steps.  :func:`load_strict` turns text into JSON values and
refuses what :mod:`json` would silently accept (a key given twice, ``NaN``,
``Infinity``).  :func:`violations` then walks the value against :data:`CERTIFICATE`,
the one declaration of the layout, and returns one message per violation, each naming
its place (``conditions[12].condition.on_domain``) and what is accepted there.  Only a
value without violations is handed to the constructors (``PolySystem.from_json``,
``Condition.from_json``), so a string ``"false"`` is never read as a flag, a float
exponent ``2.5`` is never read as ``2`` and an unknown key is never ignored.

The schema is structural (types, shapes, names); the meaning of the data (identities,
cone membership, references between names) is checked by :mod:`.verify`.
"""

from __future__ import annotations

import json
import math
import re
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

from ..claims.kinds import KINDS
from ..hybrid.casadi_poly import NUMBERS

FORMAT = "symhop-sos-certificate/3"
STATUSES: tuple[str, ...] = ("certified", "refuted", "undecided", "vacuous")
_RATIONAL = re.compile(r"-?[0-9]+(/[0-9]+)?")


class CertificateInputError(ValueError):
    """The input is not a certificate at all (missing, unreadable, empty, not JSON)."""


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


class _DuplicateKey(ValueError):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _no_constant(name: str) -> None:
    raise ValueError(f"{name} is not a number a certificate may hold")


def load_strict(text: str, where: str) -> tuple[object, list[str]]:
    """JSON value of ``text`` and the violations found while reading it.

    Raises :class:`CertificateInputError` when ``text`` is empty or not JSON at all
    (truncated, garbage).  A duplicate key is a violation (the file is JSON, but two
    values compete for one name), reported as such and not resolved.
    """
    if not text.strip():
        raise CertificateInputError(f"{where} is empty (expected a JSON certificate)")
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates,
                          parse_constant=_no_constant), []  # type: ignore[arg-type]
    except _DuplicateKey as exc:
        data = json.loads(text)  # it parses: report the key, and check nothing else
        return data, [f"key {exc.key!r} appears twice in one object (a JSON key must be "
                      "unique; which value counts would be a guess)"]
    except json.JSONDecodeError as exc:
        raise CertificateInputError(f"{where} is not JSON (line {exc.lineno}, column "
                                    f"{exc.colno}: {exc.msg}); truncated or not a "
                                    "certificate") from None
    except (ValueError, RecursionError) as exc:
        raise CertificateInputError(f"{where}: {exc}") from None


# -- the schema language --------------------------------------------------------------------
@dataclass
class Context:
    """What a check needs besides the value: the number of state variables."""

    nvars: int = -1
    errors: list[str] = field(default_factory=list)

    def bad(self, path: str, text: str) -> None:
        self.errors.append(f"{path}: {text}")


def _describe(value: object) -> str:
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the string {value[:40]!r}"
    if value is None:
        return "null"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    return "a list" if isinstance(value, list) else "an object"


Check = Callable[[object, str, Context], None]


def string(value: object, path: str, ctx: Context) -> None:
    if not isinstance(value, str):
        ctx.bad(path, f"expected a string, got {_describe(value)}")


def boolean(value: object, path: str, ctx: Context) -> None:
    if not isinstance(value, bool):
        ctx.bad(path, f"expected a boolean (true or false), got {_describe(value)}")


#: Digits allowed in a numerator or denominator (Python's own int-parsing limit is 4300;
#: a certificate needs far fewer, and a longer one is a malformed entry, not a crash).
MAX_DIGITS = 4000


def rational(value: object, path: str, ctx: Context) -> None:
    """An exact rational written ``"p"`` or ``"p/q"`` (integers, ``q > 0``)."""
    if not isinstance(value, str) or not _RATIONAL.fullmatch(value):
        ctx.bad(path, f"expected an exact rational string 'p/q', got {_describe(value)}")
    elif any(len(part.lstrip("+-")) > MAX_DIGITS for part in value.split("/")):
        ctx.bad(path, f"a rational with more than {MAX_DIGITS} digits ({len(value)} characters)")
    elif "/" in value and int(value.split("/")[1]) == 0:
        ctx.bad(path, f"zero denominator in {value!r}")


def decimal(value: object, path: str, ctx: Context) -> None:
    """A float written as its shortest round-trip decimal (``"9.81"``): a parameter."""
    ok = isinstance(value, str)
    try:
        ok = ok and math.isfinite(float(value)) and repr(float(value)) == value  # type: ignore[arg-type]
    except ValueError:
        ok = False
    if not ok:
        ctx.bad(path, f"expected a finite decimal as Python writes it ('9.81'), got "
                f"{_describe(value)}")


# -- limits: the work of a verification is bounded by the file's size and these --------------
#: the largest exponent of one variable in a monomial (the hopper's certificate: 4)
MAX_EXPONENT = 64
#: the largest total degree of a monomial (the hopper's: 4)
MAX_DEGREE = 64
#: the most state variables (the hopper: 6)
MAX_VARIABLES = 64
#: the most terms of one polynomial (the hopper's largest: 27)
MAX_TERMS = 20_000
#: the most claims of one certificate (the hopper's: 672)
MAX_CLAIMS = 100_000
#: the most modes, and the most guards, of one system (the hopper's: 32 and 160)
MAX_PARTS = 10_000
#: the largest Gram basis, so the largest Gram matrix side (the hopper's: 11)
MAX_GRAM = 400
#: the most multipliers of one proof (the hopper's: 19)
MAX_MULTIPLIERS = 1_000


def _too_many(value: list[Any], limit: int, path: str, what: str, ctx: Context) -> bool:
    if len(value) <= limit:
        return False
    ctx.bad(path, f"{len(value)} {what} is out of range (accepted: at most {limit})")
    return True


def exponents(value: object, path: str, ctx: Context) -> None:
    if not isinstance(value, list) or len(value) != ctx.nvars:
        ctx.bad(path, f"expected a list of {ctx.nvars} exponents, got {_describe(value)}"
                + (f" of length {len(value)}" if isinstance(value, list) else ""))
        return
    for i, e in enumerate(value):
        if isinstance(e, bool) or not isinstance(e, int) or e < 0:
            ctx.bad(f"{path}[{i}]", f"an exponent is a non-negative integer, got "
                    f"{_describe(e)}")
        elif e > MAX_EXPONENT:
            ctx.bad(f"{path}[{i}]", f"exponent {e} is out of range (accepted: 0 to "
                    f"{MAX_EXPONENT})")
            return
    total = sum(e for e in value if type(e) is int)
    if total > MAX_DEGREE:
        ctx.bad(path, f"monomial degree {total} is out of range (accepted: 0 to "
                f"{MAX_DEGREE})")


def poly(value: object, path: str, ctx: Context) -> None:
    """``[[exponents, "p/q"], ...]``, each monomial once."""
    if not isinstance(value, list):
        ctx.bad(path, f"a polynomial is a list of [exponents, 'p/q'] terms, got "
                f"{_describe(value)}")
        return
    if _too_many(value, MAX_TERMS, path, "terms", ctx):
        return
    seen: set[tuple[object, ...]] = set()
    for k, term in enumerate(value):
        where = f"{path}[{k}]"
        if not isinstance(term, list) or len(term) != 2:
            ctx.bad(where, f"a term is [exponents, 'p/q'], got {_describe(term)}")
            continue
        before = len(ctx.errors)
        exponents(term[0], f"{where}[0]", ctx)
        rational(term[1], f"{where}[1]", ctx)
        if len(ctx.errors) == before:
            key = tuple(term[0])
            if key in seen:
                ctx.bad(where, f"monomial {list(key)} listed twice")
            seen.add(key)


def one_of(*choices: str) -> Check:
    def check(value: object, path: str, ctx: Context) -> None:
        if value not in choices or not isinstance(value, str):
            ctx.bad(path, f"expected one of {', '.join(choices)}, got {_describe(value)}")
    return check


def nullable(inner: Check) -> Check:
    def check(value: object, path: str, ctx: Context) -> None:
        if value is not None:
            inner(value, path, ctx)
    return check


def list_of(inner: Check, *, unique: bool = False, length: Callable[[Context], int] | None
            = None, nonempty: bool = False, key: str = "",
            most: tuple[int, str] | None = None) -> Check:
    """A list of ``inner``; ``unique``: no value twice; ``key``: no two objects with the
    same value of ``key`` (a name); ``most``: at most ``(limit, what)`` entries."""
    def check(value: object, path: str, ctx: Context) -> None:
        if not isinstance(value, list):
            ctx.bad(path, f"expected a list, got {_describe(value)}")
            return
        if most is not None and _too_many(value, most[0], path, most[1], ctx):
            return
        if length is not None and len(value) != length(ctx):
            ctx.bad(path, f"expected {length(ctx)} entries, got {len(value)}")
        if nonempty and not value:
            ctx.bad(path, "must not be empty")
        for i, item in enumerate(value):
            inner(item, f"{path}[{i}]", ctx)
        if unique or key:
            names = Counter(json.dumps(v.get(key) if key and isinstance(v, dict) else v,
                                       sort_keys=True) for v in value)
            what = f"{key} " if key else ""
            for v in sorted(n for n, k in names.items() if k > 1):
                ctx.bad(path, f"{what}{v} listed {names[v]} times (must be unique)")
    return check


def mapping(inner: Check) -> Check:
    def check(value: object, path: str, ctx: Context) -> None:
        if not isinstance(value, dict):
            ctx.bad(path, f"expected an object, got {_describe(value)}")
            return
        for key, item in value.items():
            inner(item, f"{path}.{key}", ctx)
    return check


def obj(required: Mapping[str, Check], optional: Mapping[str, Check] | None = None) -> Check:
    """An object with exactly these keys (``optional`` ones may be absent)."""
    opt = dict(optional or {})

    def check(value: object, path: str, ctx: Context) -> None:
        if not isinstance(value, dict):
            ctx.bad(path, f"expected an object, got {_describe(value)}")
            return
        for key in required:
            if key not in value:
                ctx.bad(path, f"missing key {key!r}")
        for key, item in value.items():
            inner = required.get(key, opt.get(key))
            if inner is None:
                known = ", ".join(sorted([*required, *opt]))
                ctx.bad(f"{path}.{key}", f"unknown key (known: {known})")
            else:
                inner(item, f"{path}.{key}", ctx)
    return check


def _nonneg_int(value: object, path: str, ctx: Context) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        ctx.bad(path, f"expected a non-negative integer, got {_describe(value)}")


# -- the certificate ----------------------------------------------------------------------------
_names = list_of(string, unique=True)
_vector = list_of(rational, length=lambda ctx: ctx.nvars)

MODE = obj({"name": string, "flow": list_of(poly, length=lambda ctx: ctx.nvars),
            "domain": list_of(poly), "domain_names": _names,
            "constraints": list_of(poly), "constraint_names": _names})
GUARD = obj({"name": string, "source": string, "target": string, "function": poly,
             "reset": nullable(list_of(poly, length=lambda ctx: ctx.nvars))})
SYSTEM = obj({"name": string, "state_names": list_of(string, unique=True, nonempty=True,
                                                     most=(MAX_VARIABLES, "state names")),
              "modes": list_of(MODE, nonempty=True, key="name", most=(MAX_PARTS, "modes")),
              "guards": list_of(GUARD, key="name", most=(MAX_PARTS, "guards"))})
BALL = obj({"center": _vector, "scale": _vector})
CONDITION = obj({
    "kind": one_of(*KINDS), "function": string,
    "mode": string, "guard": string, "rate": rational, "eps": rational, "on_domain": boolean,
    "valid": boolean, "ball": nullable(BALL), "level": nullable(rational),
    "constraint": nullable(poly), "constraint_name": string})
CONES = one_of("sos", "sdsos", "dsos")
_GRAM_SIDE = (MAX_GRAM, "Gram rows or columns")
GRAM = list_of(list_of(rational, most=_GRAM_SIDE), most=_GRAM_SIDE)
BASIS = list_of(exponents, most=(MAX_GRAM, "basis monomials"))
SCALING = list_of(rational, most=(MAX_GRAM, "scalings"))
MULTIPLIER = obj({"name": string, "kind": one_of("sos", "free")},
                 {"basis": BASIS, "gram": GRAM, "scaling": SCALING, "poly": poly})
PROOF = obj({"multipliers": list_of(MULTIPLIER, key="name",
                                    most=(MAX_MULTIPLIERS, "multipliers")),
             "sos": obj({"basis": BASIS, "gram": GRAM}, {"scaling": SCALING})},
            {"local_functions": mapping(poly)})
COUNTEREXAMPLE = obj({"kind": one_of("point", "equilibrium"), "point": _vector},
                     {"value": rational})
RECORD = obj({"id": string, "condition": CONDITION, "claim": string,
              "status": one_of(*STATUSES), "reason": string, "cone": CONES},
             {"solver": obj({"name": string, "status": string}), "proof": PROOF,
              "counterexample": COUNTEREXAMPLE, "witness": _vector})
ORIGIN = obj({"model": string, "controller": string, "psi": string, "kinematics": string,
              "params": mapping(decimal), "modes": nullable(_names), "cone": CONES,
              "level": rational,
              "templates": mapping(obj({"degree": _nonneg_int, "min_degree": _nonneg_int})),
              "code": obj({"version": string, "source": string})})


#: The origin of a model loaded by the model loader (:mod:`certify.sos.models.zoo`): its loader
#: target and options instead of the hopper's controller, psi and kinematics.
MODEL_ORIGIN = obj({"model": string, "target": string, "options": mapping(string),
                    "params": mapping(decimal), "cone": CONES,
                    "code": obj({"version": string, "source": string})})


def any_origin(value: object, path: str, ctx: Context) -> None:
    """The hopper's origin, or a loaded model's (the one with a loader ``target``)."""
    (MODEL_ORIGIN if isinstance(value, dict) and "target" in value else ORIGIN)(value, path, ctx)


def _records_unique(value: object, path: str, ctx: Context) -> None:
    if not isinstance(value, list):
        return
    if len(value) > MAX_CLAIMS:
        return  # refused for its length already
    ids = Counter(r["id"] for r in value if isinstance(r, dict) and isinstance(r.get("id"), str))
    for cid in sorted(i for i, k in ids.items() if k > 1):
        ctx.bad(path, f"claim id {cid!r} appears {ids[cid]} times (ids are unique)")


def violations(data: object) -> list[str]:
    """Every way ``data`` departs from the certificate schema (empty: it conforms)."""
    ctx = Context()
    if not isinstance(data, dict):
        return [f"a certificate is a JSON object, got {_describe(data)}"]
    system = data.get("system")
    names = system.get("state_names") if isinstance(system, dict) else None
    ctx.nvars = len(names) if isinstance(names, list) else 0
    top = obj({"format": one_of(FORMAT), "numbers": one_of(NUMBERS),
               "origin": nullable(any_origin), "system": SYSTEM,
               "functions": mapping(mapping(poly)),
               "conditions": list_of(RECORD, nonempty=True,
                                     most=(MAX_CLAIMS, "claims"))})
    top(data, "certificate", ctx)
    _records_unique(data.get("conditions"), "certificate.conditions", ctx)
    return ctx.errors


def check_format(data: object, where: str) -> None:
    """Raise :class:`CertificateInputError` unless ``data`` says it is a certificate."""
    fmt = data.get("format") if isinstance(data, dict) else None
    if fmt == FORMAT:
        return
    if isinstance(fmt, str) and fmt.startswith("symhop-sos-certificate/"):
        raise CertificateInputError(f"{where} is a {fmt} file; this version reads {FORMAT} "
                                    "(re-run symhop certify)")
    raise CertificateInputError(f"{where} is not a symhop certificate (no \"format\": "
                                f"\"{FORMAT}\")")


__all__: Sequence[str] = ("FORMAT", "STATUSES", "CertificateInputError", "check_format",
                          "load_strict", "violations")
