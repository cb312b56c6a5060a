"""What a region certificate may ask ``verify`` to compute, and its problem read back.

Every number a file chooses that sets an amount of work (Taylor order, step lengths,
box, tile and link counts, the drop plan) is checked against :data:`LIMITS` and the
``MAX_*`` bounds before any enclosure, each violation one message; the problem is read
back bound to its model (:func:`spec_from_dict`, :mod:`.binding`).
"""

from __future__ import annotations

import math
from typing import Any

from .chain import ChainPlan
from .problems import VanDerPol

__all__ = ["LIMITS", "MAX_BOXES", "MAX_GRID", "MAX_LINKS", "MAX_SHRINK", "MAX_TILES",
           "fields_checked", "plan_checked", "plan_json", "plan_of", "spec_from_dict", "too_large"]

#: Bounds of what a certificate may ask verify to compute, each checked before any
#: enclosure (a file is data: it must not choose an unbounded amount of work). A
#: remainder target ``tol`` below 1e-20 drives every step to its length floor, so each
#: flow runs to its step cap: that is where its lower bound comes from.
LIMITS = {"order": (1, 40), "h0": (1e-12, 10.0), "tol": (1e-20, 1.0),
          "t_min": (0.0, 1000.0), "window_step": (1e-12, 1.0),
          "touchdown_section": (0.0, 1.0)}
MAX_BOXES = 4096  # sub-boxes of S
#: tiles of the drop set D in one file (a shard's, or the whole set's): a chart set's
#: box of z is mostly tiles outside D (no links), and its +-0.01 on the compass gait
#: is 25,668 tiles (--region-drop-tiles 36)
MAX_TILES = 32768
MAX_GRID = 65536  # first tiles of the drop set D (the plan's grid, divided into shards)
MAX_LINKS = 32  # returns of one chain
MAX_SHRINK = 1e3  # the chains' search rule: a link at most this many times the last


def too_large(doc: dict[str, Any]) -> str | None:
    """Why the file's boxes or chains are more than verify computes, or ``None``."""
    boxes, chains = doc.get("boxes"), doc.get("chains", [])
    if not isinstance(boxes, list) or not isinstance(chains, list):
        return "boxes and chains must be lists"
    if len(boxes) > MAX_BOXES or len(chains) > MAX_TILES:
        return f"at most {MAX_BOXES} boxes and {MAX_TILES} chains"
    if any(not isinstance(c, dict) or not isinstance(c.get("links", []), list)
           or len(c.get("links", [])) > MAX_LINKS for c in chains):
        return f"a chain has at most {MAX_LINKS} links"
    return None


def _number(d: dict[str, Any], key: str, integer: bool = False) -> float:
    """``d[key]`` as a number within :data:`LIMITS` (one-line ``ValueError`` otherwise)."""
    v = d[key]
    lo, hi = LIMITS[key]
    kinds = (int,) if integer else (int, float)
    if isinstance(v, bool) or not isinstance(v, kinds) or not lo <= v <= hi:
        what = "an integer" if integer else "a number"
        raise ValueError(f"problem.{key} must be {what} in [{lo:g}, {hi:g}], got {v!r}")
    return v


def _backend(d: dict[str, Any]) -> Any:
    """The file's backend (absent: ``arb``; :class:`.spec.Settings` checks its name); a
    compiled one only with this symhop's own interval code (verify recomputes with the
    code the proof was made with)."""
    backend = d.get("backend", "arb")
    if backend == "compiled":
        from .compiled.library import code_digest

        mine = code_digest()
        if d.get("interval_code") != mine:
            raise ValueError(f"problem.interval_code {str(d.get('interval_code'))[:16]}... is "
                             f"not this symhop's interval code {mine[:16]}...: verify "
                             "recomputes only with the code the proof was made with")
    return backend


def spec_from_dict(d: dict[str, Any], trust_model: bool = False) -> Any:
    """The problem the file's ``problem`` names, bound to its model: the settings within
    :data:`LIMITS`, the model rebuilt from the origin (:func:`.binding.rebuild`) and its
    extracted closed loop's digest equal to the file's (:class:`.binding.BindingError`
    otherwise)."""
    from .binding import BindingError, rebuild
    from .problems import Settings

    kind = d.get("kind")
    if kind not in ("van_der_pol", "contact", "hybrid"):
        raise ValueError(f"unknown problem kind {kind!r}")
    settings = Settings(int(_number(d, "order", integer=True)), float(_number(d, "h0")),
                        float(_number(d, "tol")), _backend(d))
    if not isinstance(d.get("origin"), dict) or not isinstance(d.get("digest"), str):
        raise ValueError("problem.origin must be an object and problem.digest a string")
    model = rebuild(d["origin"], trust_model)
    spec: Any
    if kind == "van_der_pol":
        spec = VanDerPol.of(model, t_min=float(_number(d, "t_min")), settings=settings)
    elif kind == "hybrid":
        from .hybrid_map import HybridRegion

        spec = HybridRegion.from_dict(d, model, settings)
    else:
        from .contact_map import ContactRegion

        spec = ContactRegion.of(model, settings=settings,
                                window_step=float(_number(d, "window_step")),
                                touchdown_section=float(_number(d, "touchdown_section")))
    if spec.digest != d["digest"]:
        raise BindingError(f"its digest {d['digest'][:16]}... is not the digest "
                           f"{spec.digest[:16]}... of the closed loop its origin builds "
                           f"({d['origin'].get('target')}): the proof is of another system")
    return spec


TOP_KEYS = frozenset({"format", "problem", "coordinates", "region", "norm_T", "boxes",
                      "drops", "chains", "drops_converge", "certified", "contraction_bound",
                      "reason", "seconds", "chain_seconds"})
BOX_KEYS = frozenset({"box", "image", "dp", "time"})
CHAIN_KEYS = (frozenset({"box", "links"}), frozenset({"box", "links", "error"}),
              frozenset({"box", "links", "outside"}), frozenset({"box", "links", "wave"}))


def fields_checked(doc: dict[str, Any], spec: Any, boxes: list[dict[str, Any]],
                   chains: list[dict[str, Any]]) -> str | None:
    """The file holds exactly the fields :meth:`RegionResult.as_dict` writes, its problem
    is the parsed one written back, and its timings are times: nothing a reader sees is
    left unchecked (rejected: added keys such as ``"claim"``, edited problems, negative
    seconds)."""
    keys = TOP_KEYS | {"shard"} if "shard" in doc else TOP_KEYS
    if set(doc) != keys:
        extra, missing = sorted(set(doc) - keys), sorted(keys - set(doc))
        return f"the file's fields differ from a certificate's: extra {extra}, missing {missing}"
    if doc["problem"] != spec.as_dict():
        return f"the file's problem {doc['problem']!r} is not its parsed form {spec.as_dict()!r}"
    for k, b in enumerate(boxes):
        if set(b) != BOX_KEYS:
            return f"box {k}: fields {sorted(b)}, a certified box has {sorted(BOX_KEYS)}"
    for k, c in enumerate(chains):
        if frozenset(c) not in CHAIN_KEYS:
            return (f"chain {k}: fields {sorted(c)}, a chain has box, links (and error, "
                    "outside or wave)")
        if "outside" in c and c["outside"] is not True:
            return f"chain {k}: its 'outside' field must be true"
        if "wave" in c and not (type(c["wave"]) is int and c["wave"] > 0):
            return f"chain {k}: its 'wave' field must be an integer > 0 (absent for wave 0)"
    for key in ("seconds", "chain_seconds"):
        v = doc[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v < math.inf:
            return f"the file's {key!r} must be a finite number of seconds >= 0, got {v!r}"
    return None


def plan_checked(d: Any, n: int) -> ChainPlan:
    """The file's drop plan with every field in its range (the plan is a search rule,
    but what it states must be true of the chains; :func:`_stored_chains`)."""
    if not isinstance(d, dict) or set(d) - {"chart"} != {"lower", "upper", "counts",
                                                        "max_links", "min_side", "shrink"}:
        raise ValueError("drops must hold lower, upper, counts, max_links, min_side, shrink "
                         "(and optionally chart)")
    c = d.get("chart", [[], []])
    if not (isinstance(c, list) and len(c) == 2 and all(isinstance(v, list) for v in c)):
        raise ValueError("drops.chart must be [lower, upper] of the section's chart")
    for key, values in (("lower", d["lower"]), ("upper", d["upper"]), ("chart", c[0] + c[1])):
        if not isinstance(values, list) or not all(
                isinstance(v, str) and float.fromhex(v).hex() == v for v in values):
            raise ValueError(f"drops.{key} must hold doubles written as float.hex() "
                             "writes them")
    plan = plan_of(d)
    if plan.chart is not None and not (
            len(plan.chart[0]) == len(plan.chart[1]) == n
            and all(math.isfinite(a) and math.isfinite(b) and a < b
                    for a, b in zip(*plan.chart))):
        raise ValueError(f"drops.chart needs {n} finite sides lower < upper")
    if len(plan.lower) != n or len(plan.upper) != n or len(plan.counts) != n:
        raise ValueError(f"drops.lower, upper and counts need {n} entries each")
    if not all(math.isfinite(a) and math.isfinite(b) and a <= b
               for a, b in zip(plan.lower, plan.upper)):
        raise ValueError("drops: each side must be a finite interval lower <= upper")
    if any(isinstance(c, bool) or not isinstance(c, int) or c < 1 for c in d["counts"]) or (
            math.prod(plan.counts) > MAX_GRID):
        raise ValueError(f"drops.counts must be integers >= 1 making at most {MAX_GRID} first "
                         f"tiles (divided into shards of at most {MAX_TILES} tiles per file)")
    ml = d["max_links"]
    if isinstance(ml, bool) or not isinstance(ml, int) or not 1 <= ml <= MAX_LINKS:
        raise ValueError(f"drops.max_links must be an integer in [1, {MAX_LINKS}], got {ml!r}")
    for key, hi in (("min_side", 1.0), ("shrink", MAX_SHRINK)):
        v = d[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v <= hi:
            raise ValueError(f"drops.{key} must be a number in (0, {hi:g}], got {v!r}")
    return plan


def plan_json(p: ChainPlan) -> dict[str, Any]:
    """The chain plan as a certificate writes it (``chart`` only for a chart set)."""
    return {"lower": [v.hex() for v in p.lower], "upper": [v.hex() for v in p.upper],
            "counts": list(p.counts), "max_links": p.max_links, "min_side": p.min_side,
            "shrink": p.shrink,
            **({} if p.chart is None else
               {"chart": [[v.hex() for v in p.chart[0]], [v.hex() for v in p.chart[1]]]})}


def plan_of(d: dict[str, Any]) -> ChainPlan:
    """The drop plan as written (:func:`plan_json`), unchecked."""
    return ChainPlan(tuple(float.fromhex(v) for v in d["lower"]),
                     tuple(float.fromhex(v) for v in d["upper"]),
                     tuple(int(v) for v in d["counts"]), int(d["max_links"]),
                     float(d["min_side"]), float(d["shrink"]),
                     None if "chart" not in d else (
                         tuple(float.fromhex(v) for v in d["chart"][0]),
                         tuple(float.fromhex(v) for v in d["chart"][1])))
