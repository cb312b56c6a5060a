"""``symhop orbit``: a model's cycle as a fixed point of its return map (the hopper's:
the hopping gait at the apex)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from .common import add_model_options, model_from_args, params_record, positive

HELP = "fixed point, Floquet multipliers and stability of a model's cycle"
#: what --help says of the command (argparse refills the lines)
DESCRIPTION = """
Newton on the model's return map (exact Jacobian: state-transition matrices and saltation
matrices), from its section's guess (the hopper: a level apex at --height). Every
multiplier is given with the run's error bound; one below it is reported as < bound.
Exit status 1 when there is no cycle: Newton does not converge, the orbit collapses
(Zeno), or the flow never returns to the section from the guess."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("orbit", help=HELP, description=DESCRIPTION)
    add_model_options(p)
    p.add_argument("--height", type=positive, default=None,
                   help="a model whose initial state has a height (the hopper): Newton "
                        "starts from a level drop at this height [m] (default: the "
                        "section's guess, 3.5 m for the hopper)")
    p.add_argument("--step", type=positive, default=None,
                   help="a fixed step [s] instead of the adaptive engine (default: "
                        "adaptive, the accuracy check then repeats at rtol / 100)")
    p.add_argument("--no-fd", action="store_true",
                   help="skip the finite-difference and step-halving checks")
    p.add_argument("--roa", action="store_true",
                   help="also a sampled sublevel-set estimate of the region of attraction "
                        "(32 directions x 10 radii of the Lyapunov function; all cores)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    from .region import add_region_options

    add_region_options(p, positive)
    p.set_defaults(func=run)


def seed_of(args: argparse.Namespace, spec: Any) -> dict[str, float] | None:
    """Newton's seed of ``--height`` (a key of the model's initial-state builder)."""
    if args.height is None:
        return None
    if "height" not in tuple(spec.initial.keys):
        raise ValueError(f"--height: model {spec.name!r} has no initial height (its initial "
                         "state takes " + ", ".join(spec.initial.keys) + "); it starts from "
                         "its section's guess")
    return {"height": args.height}


def run(args: argparse.Namespace) -> int:
    from certify.orbit import ReturnMapError
    from certify.orbit.model import analyse_model, cycle_events, section_title

    from .region import check_region_args, region_option_given

    given = None if args.certify_region else region_option_given(args)
    if given is not None:
        raise ValueError(f"{given} needs --certify-region (the region proof it sets up)")
    spec = model_from_args(args)
    if args.certify_region:
        check_region_args(args, spec)
    step = spec.step if args.step is None else args.step
    seed = seed_of(args, spec)
    spec.the_section()  # a model without a section is a usage error (exit 2)
    try:
        result = analyse_model(spec, step=step, seed=seed, check_fd=not args.no_fd,
                               check_step=not args.no_fd)
    except ReturnMapError as exc:  # an answer: from the guess the map is undefined
        line = f"no cycle of model {spec.name} ({spec.controller}): {exc}"
        if args.json:
            json.dump({"model": spec.name, "controller": spec.controller, "converged": False,
                       "message": line}, sys.stdout)
            sys.stdout.write("\n")
        else:
            print(f"NO CYCLE: {line}; exit status 1")
        return 1
    title = section_title(spec)
    # exit 1, like a rejected verification: the command ran, its answer is "no cycle"
    code = 0 if result.full.converged else 1
    if args.certify_region:
        from .region import run_region

        return run_region(args, spec, result)
    roa = None
    if args.roa:
        if result.certificate is None or not result.certificate.passed:
            raise ValueError("--roa needs a certified Lyapunov function (a stable cycle)")
        from certify.orbit.roa import sublevel_estimate

        roa = sublevel_estimate(spec, result.full.y, result.certificate.P, step=step,
                                progress=not args.json)
    if args.json:
        from certify.orbit.cycle import finite_or_null

        data = result.as_dict()
        extra: dict[str, Any] = {"sublevel_estimate": None if roa is None else roa.as_dict(),
                 "params": params_record(spec)}
        if spec.system.guards:
            extra["cycle_events"] = cycle_events(spec, result.full, step=step)
        data.update(finite_or_null(extra, "", data.setdefault("unmeasured", {})))
        json.dump(data, sys.stdout, allow_nan=False)  # strict JSON: no NaN, no Infinity
        sys.stdout.write("\n")
        return code
    _print_text(spec, result, title, step, roa)
    if code:
        print(f"NOT CONVERGED: no cycle ({result.full.message}); exit status 1")
    return code


def _print_text(spec: Any, result: Any, title: str, step: float | None, roa: Any) -> None:
    """The human-readable report of ``symhop orbit``."""
    from certify.orbit.model import cycle_events, format_fixed_point

    from ..engine import DEFAULT

    print(f"model {spec.name}, controller {result.controller} ({spec.system.name}), "
          f"{result.seconds:.1f} s")
    if step is not None:
        whose = "the model's own" if step == spec.step else "--step"
        print(f"steps: fixed {step:g} s ({whose}; no error control)")
    for line in format_fixed_point(result.full, title):
        print(line)
    if spec.system.guards:
        for ev in cycle_events(spec, result.full, step=step):
            after = ", ".join(f"{k}={v:.10g}" for k, v in (ev["state_after"] or {}).items())
            print(f"  event at t = {ev['time']:.10g} s ({', '.join(ev['guards'])}); after: "
                  f"{after}")
    for _, sub_title, fp in result.subsystems:
        if fp is not None:
            for line in format_fixed_point(fp, sub_title):
                print(line)
    if result.fd_error == result.fd_error:
        print(f"finite-difference cross-check of the Jacobian: max relative error "
              f"{result.fd_error:.1e}")
    if result.step_error == result.step_error:
        how = (f"step halving ({step:g} -> {step / 2:g} s)" if step is not None else
               f"accuracy check (rtol {DEFAULT.rtol:g} -> {DEFAULT.rtol / 100:g})")
        print(f"{how}: max |dA| = {result.step_error:.1e}, max |d lambda| = "
              f"{result.multiplier_step_error:.1e}")
    cert = result.certificate
    if cert is None:
        print("Lyapunov LMI: not attempted (the cycle is not asymptotically stable)")
    else:
        print(f"Lyapunov LMI P - A^T P A > 0: {result.certificate_word()} "
              f"({cert.message}; solver {cert.solver_status})")
        if cert.passed:
            res = result.full.resolution
            # V(A dy) <= c V(dy) with c ~ rho^2: below the multipliers' resolution it is
            # a bound too
            small = res == res and cert.contraction ** 0.5 <= res
            c = (f"< {res:.1e} (below what the run resolves)" if small
                 else f"{cert.contraction:.6g}")
            print(f"  float estimates: V(A dy) <= {c} V(dy); "
                  f"cond(P) = {cert.condition:.3g}; survives |dA|_2 < {cert.robust_to:.2e}")
    if roa is not None:
        print(f"sampled sublevel set (not certified): V(P(y)) < V(y) at all "
              f"{roa.directions} directions for every radius sqrt(V) <= {roa.radius:.3g} "
              f"({roa.wall_time:.0f} s)")
