"""``symhop orbit --certify-region``: a rigorous region of attraction (certify.region).

The float fixed point only centres the box and chooses the norm; the proof is the
ball-arithmetic enclosure of the return map over every sub-box (docs/certified-gait.md).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ..io import write_text


def add_region_options(p: argparse.ArgumentParser, positive: Any) -> None:
    g = p.add_argument_group("rigorous region of attraction (--certify-region)")
    g.add_argument("--certify-region", action="store_true",
                   help="prove, in ball arithmetic, that a box S of section states around the "
                        "fixed point contracts into itself (every state in S converges to the "
                        "cycle); writes a certificate that `symhop verify` re-checks")
    g.add_argument("--region-tilt", type=positive, default=1e-6,
                   help="hopper: half-width of S in theta and phi [rad] (default 1e-6)")
    g.add_argument("--region-z", type=positive, default=1e-6,
                   help="hopper: half-width of S in the apex height [m] (default 1e-6)")
    g.add_argument("--region-rate", type=positive, default=1e-6,
                   help="hopper: half-width of S in thetadot and phidot [rad/s] (default 1e-6)")
    from .region_any import add_hybrid_options

    add_hybrid_options(g, positive)
    g.add_argument("--region-boxes", type=int, default=1,
                   help="sub-boxes per side of S (default 1; the hopper splits theta and phi)")
    g.add_argument("--certificate", default="region-certificate.json", metavar="FILE.json",
                   help="where the region certificate is written (default region-certificate.json)")
    g.add_argument("--region-drops", type=positive, default=None, metavar="R",
                   help="hopper: also prove that every level drop from --height (default "
                        "3.5 m) with |theta0|, |phi0| <= R converges: each tile of the drop "
                        "square is pursued by C^0 enclosures P(B), P^2(B), ... until inside "
                        "S (a tile that does not shrink is split)")
    g.add_argument("--region-drop-tiles", type=int, default=1, metavar="N",
                   help="hopper: first tiles per side of the drop square (default 1)")
    g.add_argument("--region-split", type=int, default=3, metavar="K",
                   help="hopper: a drop tile is split at most K times (default 3)")
    g.add_argument("--region-shrink", type=positive, default=0.7, metavar="F",
                   help="hopper: a chain gives up when a link is more than F times the size "
                        "of the one before (default 0.7; a search rule, not part of the "
                        "proof: a link may grow once and the next one collapse)")
    g.add_argument("--region-shard", default=None, metavar="I/N",
                   help="hopper: prove shard I of N of the drop tiles (grid tiles k with k mod "
                        "N = I; all/N: every shard in turn), each in its own certificate "
                        "FILE.shard-I-of-N.json; a shard already written is skipped; "
                        "`symhop verify --merge` checks that the shards tile the drop square")
    g.add_argument("--region-samples", type=int, default=1000,
                   help="hopper: random starts in a certified S checked by plain simulation "
                        "(default 1000; 0 skips)")
    g.add_argument("--scheduler", default=None,
                   help="Dask scheduler address for the sub-boxes (default: local processes)")
    g.add_argument("--workers", type=int, default=None,
                   help="local processes (default: every core)")
    # the group's own record of its options (argparse keeps it on every group)
    p.set_defaults(region_defaults={a.dest: a.default for a in g._group_actions
                                    if a.dest != "certify_region"})


def region_option_given(args: argparse.Namespace) -> str | None:
    """The first region option given other than its default, or ``None``: without
    ``--certify-region`` it would be ignored, so it is refused (exit 2)."""
    for dest, default in getattr(args, "region_defaults", {}).items():
        if getattr(args, dest, default) != default:
            return "--" + dest.replace("_", "-")
    return None


def check_region_args(args: argparse.Namespace, spec: Any) -> None:
    """Reject bad region options before any computation (one-line errors, exit 2)."""
    from certify.region.binding import origin_of
    from certify.region.schema import MAX_BOXES, MAX_SHRINK, MAX_TILES

    from .region_any import contact_path

    contact = contact_path(args, spec)
    if not contact and args.region_drops is not None:
        raise ValueError("--region-drops needs the contact path (the model's family of level "
                         "drops); on --region-path events give a box of z with --region-outer")
    outer = args.region_outer is not None or args.region_outer_chart is not None
    if contact and outer:
        raise ValueError("--region-outer and --region-outer-chart need the events path "
                         "(--region-path events); the contact path chains --region-drops")
    # the contact path tiles theta and phi; the events path every coordinate of its chart
    sides = 2 if contact else max(1, spec.system.nx - 1)
    if not (args.region_boxes >= 1 and args.region_boxes ** sides <= MAX_BOXES):
        raise ValueError(f"--region-boxes must be >= 1 with at most {MAX_BOXES} boxes in all "
                         f"(<= {int(MAX_BOXES ** (1 / sides) + 1e-9)} per side here), got "
                         f"{args.region_boxes}")
    if not args.certificate.endswith(".json"):
        raise ValueError(f"--certificate must name a .json file, got {args.certificate!r}")
    if args.region_drop_tiles < 1:
        raise ValueError(f"--region-drop-tiles must be >= 1, got {args.region_drop_tiles}")
    if args.region_split < 0:
        raise ValueError(f"--region-split must be >= 0, got {args.region_split}")
    side = args.region_drop_tiles * 2 ** min(args.region_split, 64)
    shards = 1
    if args.region_shard is not None:
        from certify.region.schema import MAX_GRID
        from certify.region.shards import parse_shard

        if args.region_drops is None:
            raise ValueError("--region-shard needs --region-drops R (the set it divides)")
        if args.region_drop_tiles ** 2 > MAX_GRID:
            raise ValueError(f"--region-drop-tiles N makes N^2 first tiles, at most {MAX_GRID}"
                             f" are allowed; got N = {args.region_drop_tiles}")
        shards = parse_shard(args.region_shard, args.region_drop_tiles ** 2)[1]
    # a chart set's tiles per side follow its box of z (checked when it is built)
    chained = args.region_drops is not None or args.region_outer is not None
    if chained and side ** sides > MAX_TILES * shards:
        raise ValueError(f"--region-drop-tiles N and --region-split K make up to "
                         f"(N 2^K)^{sides} tiles, at most {MAX_TILES} per shard are allowed; "
                         f"got N = "
                         f"{args.region_drop_tiles}, K = {args.region_split}")
    if args.region_shrink > MAX_SHRINK:
        raise ValueError(f"--region-shrink must be <= {MAX_SHRINK:g}, got {args.region_shrink}")
    if args.region_samples < 0:
        raise ValueError(f"--region-samples must be >= 0, got {args.region_samples}")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if contact and any(len(m.branch) for m in spec.system.modes):
        # the enclosures give each contact set one smooth closed loop (certify/region/
        # contacts.py): a law whose switches split the contact modes has several
        raise ValueError("--certify-region supports hopper laws without switches (none, "
                         "symhop, symhop-poly, paper --psi sat), not --controller "
                         f"{spec.controller}")
    # the functions the proof will use, extracted now: a model the proof does not cover
    # (another contact physics, no loader origin) is refused before the float analysis
    if contact:  # its legs as unilateral contacts
        from certify.region.contact_map import ContactRegion

        ContactRegion.of(spec)
    else:  # any other model: events as sections (certify/region/hybrid_map.py)
        from .region_any import check_hybrid_args

        check_hybrid_args(args, spec)
    origin_of(spec)


def run_region(args: argparse.Namespace, spec: Any, result: Any) -> int:
    """Certify, write the certificate, report; exit 0 certified, 1 not certified."""
    import numpy as np

    from certify.region import certify_region

    from .region_any import contact_path

    contact = contact_path(args, spec)
    if not result.full.converged:
        raise ValueError("--certify-region needs the cycle's fixed point (Newton did not converge)")
    refused = unstable_reason(result)
    if refused is not None:  # a guard, not part of the proof: no proof work, no file
        return _refused(args, refused)
    from certify.region.crossing import CrossingError

    try:
        problem, y, half, counts, t, drops = _problem(args, spec, result)
    except CrossingError as exc:  # the cycle's own event sequence could not be enclosed
        return _refused(args, f"the cycle's sequence of events is not enclosed: {exc}")
    if args.region_shard is not None:
        return _run_shards(args, problem, y, half, counts, t, drops)
    res = certify_region(problem, list(y - half), list(y + half), counts, t,
                         scheduler=args.scheduler, workers=args.workers,
                         progress=not args.json, drops=drops)
    samples = drop_samples = None
    if res.certified and contact and args.region_samples:
        from certify.region.sampling import sample_region

        samples = sample_region(spec, y, y - half, y + half, n=args.region_samples)
        if res.drops_ok and drops is not None:
            drop_samples = sample_region(spec, y, np.array(drops.lower),
                                         np.array(drops.upper), n=args.region_samples)
    hybrid = chained = None
    if res.certified and not contact and args.region_samples:
        from certify.region.hybrid_sampling import sample_boxes, sample_chains

        hybrid = sample_boxes(spec, problem, res.boxes, args.region_samples)
        if drops is not None:
            chained = sample_chains(spec, problem, res.chains, drops, args.region_samples,
                                    res.region)
    against = _contradicted(hybrid) or _contradicted(chained, "the chained tiles' links")
    if against is not None:  # the proof and the engine disagree: a defect, not a claim
        return _refused(args, against)
    write_text(args.certificate, json.dumps(res.as_dict(), indent=1) + "\n")
    if args.json:
        json.dump({"certified": res.certified, "reason": res.reason,
                   "contraction_bound": res.contraction, "seconds": res.seconds,
                   "certificate": args.certificate, "boxes": len(res.boxes),
                   "drops_radius": args.region_drops if drops else None,
                   "drops_converge": res.drops_ok if drops else None,
                   "drop_tiles": len(res.chains), "drop_tiles_proven": len(res.proven_tiles),
                   "drop_tiles_outside": res.outside_tiles,
                   "chain_seconds": res.chain_seconds,
                   "samples": hybrid if samples is None else samples.as_dict(),
                   "chain_samples": chained,
                   "drop_samples": None if drop_samples is None else drop_samples.as_dict()},
                  sys.stdout)
        sys.stdout.write("\n")
    else:
        _print(args, problem, res, samples, drop_samples)
        if hybrid is not None:
            print(f"  float return map of {hybrid['samples']} random starts in the certified "
                  f"boxes (not part of the proof): {hybrid['inside']} inside every stated "
                  "enclosure (image, return time, DP)")
        if chained is not None:
            print(f"  float return maps of {chained['samples']} random starts in D (not part "
                  f"of the proof): {chained['inside']} inside every link of their tile's "
                  f"chain, {chained['uncovered']} in unproven tiles")
    return 0 if res.certified else 1


def _contradicted(hybrid: Any, where: str = "the certified boxes' stated enclosures"
                  ) -> str | None:
    """Why the float return maps contradict a certified proof, or ``None``: a map from a
    certified box outside a stated enclosure (beyond the float map's own slack), or
    stopped.  The proof and the float engine then disagree, which is a defect of one of
    them, so nothing is certified.  (A start of the contact path's check that has not
    converged within its simulated time is reported, not a contradiction: a slowly
    contracting gait may need longer.)"""
    if hybrid is None:
        return None
    bad = hybrid["samples"] - hybrid["inside"] - hybrid.get("uncovered", 0)
    if bad > 0:
        return (f"{bad} of {hybrid['samples']} float return maps leave {where} (or stop), "
                "against the proof: no certificate is written (please report this model)")
    return None


def _refused(args: argparse.Namespace, reason: str) -> int:
    """NOT CERTIFIED without a claim (before any proof work, or a proof the float
    samples contradict): no file is written; exit 1."""
    if args.json:
        json.dump({"certified": False, "reason": reason, "certificate": None}, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(f"region of attraction: NOT CERTIFIED: {reason}")
    return 1


def _run_shards(args: argparse.Namespace, problem: Any, y: Any, half: Any, counts: Any,
                t: Any, drops: Any) -> int:
    """``--region-shard``: prove the shards (certify.region.shards), one file each; exit
    0 when the core is certified and every shard run here or found is written."""
    from certify.region.shards import Shard, parse_shard, prove_shards, shard_path

    indices, count = parse_shard(args.region_shard, args.region_drop_tiles ** 2)
    core, records = prove_shards(problem, list(y - half), list(y + half), counts, t, drops,
                                 indices, count, args.certificate, scheduler=args.scheduler,
                                 workers=args.workers, progress=not args.json)
    certified = core is None or core.certified
    if not certified:  # nothing follows from chains into an uncertified core: no shard file
        write_text(args.certificate, json.dumps(core.as_dict(), indent=1) + "\n")
    if args.json:
        json.dump({"certified": certified, "reason": None if core is None else core.reason,
                   "certificate": args.certificate if not certified else None,
                   "shards": records}, sys.stdout)
        sys.stdout.write("\n")
        return 0 if certified else 1
    if core is not None:
        word = "CERTIFIED" if core.certified else "NOT CERTIFIED"
        print(f"region of attraction: {word}: {core.reason} ({core.seconds:.0f} s)")
    for r in records:
        if r["skipped"]:
            print(f"  shard {r['shard']}: already written, skipped: {r['path']}")
        else:
            print(f"  shard {r['shard']}: {r['proven']} of {r['tiles']} tiles chained into "
                  f"S, {r['seconds']:.0f} s: {r['path']}")
    if certified:  # the merge needs every shard's file, those of other runs too
        print("  check and merge (all shards written): symhop verify --merge "
              + " ".join(shard_path(args.certificate, Shard(i, count)) for i in range(count)))
    return 0 if certified else 1


def unstable_reason(result: Any) -> str | None:
    """``None`` when the float analysis says the fixed point is asymptotically stable,
    resolved (every nontrivial multiplier inside the unit circle by more than the
    accuracy check's change of the multipliers, when that was measured); else why a
    region proof is not attempted."""
    from symhop.verdict import Verdict

    full = result.full
    rho, err = float(full.spectral_radius), float(result.multiplier_step_error)
    if full.verdict is not Verdict.HOLDS:
        return (f"the float analysis says the fixed point is {full.stability} (spectral "
                f"radius {rho:.4g}); a region proof starts only from an asymptotically "
                "stable one")
    if err == err and not rho + err < 1:
        return (f"the spectral radius {rho:.4g} is not resolved below 1 (the accuracy check "
                f"moved the multipliers by {err:.2g}); a region proof starts only from a "
                "resolved asymptotically stable fixed point")
    return None


def _problem(args: argparse.Namespace, spec: Any, result: Any) -> tuple[Any, ...]:
    """``(problem, centre, half-widths, counts, T, drops)`` of the hopper or Van der Pol."""
    import numpy as np

    from certify.region.chain import ChainPlan
    from certify.region.contact_map import ContactRegion

    from .region_any import contact_path, hybrid_problem

    n = args.region_boxes
    # the proof's functions are those of the spec itself (certify.region.binding)
    if not contact_path(args, spec):
        return hybrid_problem(args, spec, result)
    # arb by default: with compiled steps the contact windows' chains of the level drops
    # come out wider (the drops at 3e-4 rad: the second return 1.5e-6 wide in z against
    # arb's 1.2e-8), although single compiled steps are as tight as arb's
    problem = ContactRegion.of(spec, backend=args.region_backend or "arb")
    y = np.asarray(result.full.y, dtype=float)  # chart z, theta, phi, thetadot, phidot
    half = np.array([args.region_z, args.region_tilt, args.region_tilt,
                     args.region_rate, args.region_rate])
    r, nt = args.region_drops, args.region_drop_tiles
    drops = None
    if r is not None:  # the level drops from --height, tiled in theta and phi
        lower, upper = problem.drops(r, {"height": 3.5 if args.height is None else args.height})
        drops = ChainPlan(lower, upper, tuple(nt if a != b else 1 for a, b in zip(lower, upper)),
                          min_side=1.0 / (nt * 2 ** args.region_split),
                          shrink=args.region_shrink)
    try:
        from certify.region.certificate import norm_matrix

        t = norm_matrix(np.asarray(result.full.jacobian, dtype=float))
    except (np.linalg.LinAlgError, StopIteration):
        t = np.eye(5)
    return problem, y, half, [1, n, n, 1, 1], t, drops


def _print(args: argparse.Namespace, problem: Any, res: Any, samples: Any,
           drop_samples: Any) -> None:
    from certify.region.cover import entered

    word = "CERTIFIED" if res.certified else "NOT CERTIFIED"
    print(f"region of attraction: {word}: {res.reason}")
    if not res.certified:
        hybrid = getattr(problem, "kind", "") == "hybrid"
        smaller = "--region-half" if hybrid else "--region-z, --region-tilt, --region-rate"
        print(f"  (a smaller S ({smaller}) or more sub-boxes (--region-boxes) may be "
              "provable; docs/region.md, Limits, says what bounds the sets)")
    print("  S = " + " x ".join(f"[{a:.10g}, {b:.10g}]" for a, b in res.region)
          + f" ({problem.coordinates}); {len(res.boxes)} boxes, {res.seconds:.0f} s; "
          f"certificate {args.certificate}")
    if getattr(problem, "kind", "") == "hybrid":
        print(f"  z: y = y* + L z, y = ({', '.join(problem.chart)}) on the section, y* = "
              f"({', '.join(f'{v:.10g}' for v in problem.centre)}), L the real Jordan "
              "basis of the float Jacobian (in the certificate)")
    if res.contraction == res.contraction:
        how = {"variational": "; DP through the variational lift",
               "lohner": "; DP by the C^1 Lohner set"}.get(getattr(problem, "dp_method", ""), "")
        print(f"  norm of {res.bounded} on S <= {res.contraction:.4g} (|T x|_inf, T from the "
              f"float Jacobian; the bound itself is rigorous{how})")
    drops = res.drops
    if drops is not None and getattr(problem, "kind", "") == "hybrid":
        word = "PROVEN" if res.drops_ok else "NOT proven"
        links = max((len(c["links"]) for c in res.proven_tiles), default=0)
        where = " (z)" if drops.chart is None else (
            f" (y - y*; the box of z that holds it in {len(res.chains)} tiles, "
            f"{res.outside_tiles} of them outside D)")
        print(f"  every state of D = {drops.sides_text()}{where} converges: {word} "
              f"({len(res.proven_tiles)} tiles chained into {entered(res.proven_tiles)} in "
              f"<= {links} returns, "
              f"{res.chain_seconds:.0f} s)")
        bad = next((c for c in res.chains if "error" in c), None)
        if bad is not None:
            print(f"  first unproven tile {bad['box']}: {bad['error']}")
        drops = None
    if drops is not None:
        word = "PROVEN" if res.drops_ok else "NOT proven"
        links = max((len(c["links"]) for c in res.proven_tiles), default=0)
        print(f"  every level drop from {drops.lower[0]:g} m with |theta0|, |phi0| <= "
              f"{drops.upper[1]:g} rad converges: {word} ({len(res.proven_tiles)} of "
              f"{len(res.chains)} tiles chained into S in <= {links} returns, "
              f"{res.chain_seconds:.0f} s)")
        if not res.certified:
            print("  (the drops were not pursued: S itself is not certified)")
        bad = next((c for c in res.chains if "error" in c), None)
        if bad is not None:
            print(f"  first unproven tile {bad['box'][1:3]}: {bad['error']}")
    for what, smp in (("S", samples), ("the drop square", drop_samples)):
        if smp is not None:
            print(f"  plain simulation of {smp.n} random starts in {what} ({smp.t_end:g} "
                  f"s each, not part of the proof): {smp.passed} converge; worst "
                  f"|last apex - y*| / |start - y*| = {smp.worst_ratio:.2g}")
