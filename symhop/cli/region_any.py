"""``--certify-region`` for any model with a return section (certify.region.hybrid_map).

The core ``S`` is a box of the coordinates ``z`` with ``y = y* + L z`` (``y`` the
section's chart, ``y*`` the float fixed point, ``L`` the real Jordan basis of the float
Jacobian): a parallelepiped in ``y``, proven to contract in the norm ``|z|_inf``.  A
further box ``D`` of ``z`` (``--region-outer``) is pursued into ``S`` by chains.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

__all__ = ["add_hybrid_options", "check_hybrid_args", "contact_path", "hybrid_problem",
           "parse_outer"]


def add_hybrid_options(g: Any, positive: Any) -> None:
    """The options of the generic path, added to the region option group ``g``."""
    g.add_argument("--region-half", type=positive, default=1e-4, metavar="R",
                   help="events path: half-width of S in the coordinates z, "
                        "y = y* + L z (y the section's chart, L the real Jordan basis of the "
                        "float Jacobian; S is a parallelepiped in y; default 1e-4)")
    g.add_argument("--region-path", choices=("contact", "events"), default=None,
                   help="contact: the model's contacts in windows of every possible contact "
                        "set, S a box (the hopper's level gait and drops; the default for a "
                        "model that supplies its contacts); events: every event a section of "
                        "its own, events that may come in either order crossed together, S a "
                        "parallelepiped of the float Jacobian's Jordan basis (every model)")
    g.add_argument("--region-backend", choices=("compiled", "arb"), default=None,
                   help="how the validated Taylor steps are computed: the model's CasADi "
                        "graphs as outward-rounded interval C (compiled; needs gcc) or "
                        "python-flint balls replaying them (arb, 10-20x slower); default "
                        "compiled on the events path, arb on the contact path; verify "
                        "recomputes with the backend the certificate names")
    g.add_argument("--region-dp", choices=("variational", "lohner"), default=None,
                   help="events path: how DP of a box is enclosed: through the return map of "
                        "the variational lift (x, Dx/dz), a second-order enclosure, or by the "
                        "C^1 Lohner set alone; default variational where the cycle crosses "
                        "no window and the model has at most 6 states")
    g.add_argument("--region-outer", default=None, metavar="LO:HI[,LO:HI...]",
                   help="events path: a further box D of z (one LO:HI for "
                        "every coordinate, or one for all) whose tiles are chained into S "
                        "(--region-drop-tiles tiles per side, --region-split, "
                        "--region-shrink)")
    g.add_argument("--region-outer-chart", default=None, metavar="LO:HI[,LO:HI...]",
                   help="events path: a further box D of the section's chart y around "
                        "the fixed point, y - y* in LO:HI (one for every coordinate, or one "
                        "for all), chained into S from the tiles of the box of z that holds "
                        "it (--region-drop-tiles along its widest side); tiles proven "
                        "outside D are skipped")


def contact_path(args: argparse.Namespace, spec: Any) -> bool:
    """Whether the region proof takes the contact path (``--region-path``; by default
    when the model supplies its contacts, :meth:`symhop.models.ModelSpec.contact_region`);
    ``ValueError`` for ``contact`` on a model without contacts."""
    has = spec.contact_region() is not None
    if args.region_path == "contact" and not has:
        raise ValueError(f"--region-path contact: model {spec.name!r} supplies no contacts; "
                         "use --region-path events")
    return has and args.region_path != "events"


def parse_outer(text: str | None, k: int, option: str = "--region-outer",
                what: str = "z") -> list[tuple[float, float]] | None:
    """The ``--region-outer`` box (``k`` sides), or ``None``; ``ValueError`` naming the
    option on bad input."""
    if text is None:
        return None
    parts = text.split(",")
    if len(parts) not in (1, k):
        raise ValueError(f"{option} needs one LO:HI or {k} (one per coordinate of {what}), "
                         f"got {text!r}")
    out = []
    for part in parts:
        try:
            lo, hi = (float(v) for v in part.split(":"))
        except ValueError:
            raise ValueError(f"{option}: {part!r} is not LO:HI (two numbers)") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"{option}: {part!r} must be finite with LO < HI")
        out.append((lo, hi))
    return out * k if len(out) == 1 else out


def _parse_chart(args: argparse.Namespace, k: int) -> list[tuple[float, float]] | None:
    """The ``--region-outer-chart`` box; ``ValueError`` with ``--region-outer`` too or
    without the fixed point inside."""
    chart = parse_outer(args.region_outer_chart, k, "--region-outer-chart", "the chart")
    if chart is not None and args.region_outer is not None:
        raise ValueError("--region-outer-chart: give D either in z (--region-outer) or in "
                         "the chart, not both")
    if chart is not None and not all(lo < 0 < hi for lo, hi in chart):
        raise ValueError("--region-outer-chart: each LO:HI must hold 0 (the fixed point)")
    return chart


def check_hybrid_args(args: argparse.Namespace, spec: Any) -> None:
    """The model's closed loop and section extracted now (refused before the float
    analysis if the proof cannot take them)."""
    from certify.region.hybrid_map import hybrid_loop

    try:
        hybrid_loop(spec)
    except ValueError as exc:
        raise ValueError(f"--certify-region: {exc}") from None
    parse_outer(args.region_outer, spec.system.nx - 1)
    _parse_chart(args, spec.system.nx - 1)


def hybrid_problem(args: argparse.Namespace, spec: Any, result: Any) -> tuple[Any, ...]:
    """``(problem, centre, half-widths, counts, T, drops)`` in the coordinates ``z``."""
    import numpy as np

    from certify.region.chain import ChainPlan, chart_plan
    from certify.region.hybrid_map import HybridRegion
    from certify.region.schema import MAX_TILES

    problem = HybridRegion.at_cycle(spec, result.full, args.region_backend or "compiled",
                                    args.region_dp)
    k = len(problem.centre)
    outer, chart = parse_outer(args.region_outer, k), _parse_chart(args, k)
    nt = args.region_drop_tiles
    rule = {"max_links": 24, "min_side": 1.0 / (nt * 2 ** args.region_split),
            "shrink": args.region_shrink}
    drops = None
    if chart is not None:  # D in the chart, held by a box of z (certify.region.chain)
        try:
            drops = chart_plan(problem.basis, [a for a, _ in chart], [b for _, b in chart],
                               nt, **rule)
        except ValueError as exc:
            raise ValueError(f"--region-outer-chart: {exc}") from None
        most = drops.most_tiles()
        if most > MAX_TILES:
            raise ValueError(f"--region-outer-chart: its box of z in {drops.counts} tiles, "
                             f"split down to 1/(N 2^K) of its sides (--region-drop-tiles, "
                             f"--region-split), makes up to {most} tiles; at most "
                             f"{MAX_TILES} are allowed")
    elif outer is not None:
        drops = ChainPlan(tuple(a for a, _ in outer), tuple(b for _, b in outer), (nt,) * k,
                          **rule)
    return (problem, np.zeros(k), np.full(k, args.region_half), [args.region_boxes] * k,
            np.eye(k), drops)
