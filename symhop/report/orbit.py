"""Report section: orbital stability of the hopping gait (return map and multipliers)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..hopper.controllers import CONTROLLERS
from . import Finding, Progress, Section
from .any_model import orbit_section as build_model  # noqa: F401 (runs on any --model)

ORDER = 50

BASIN_N = 41
BASIN_T_END = 18.0


def _fmt_multipliers(fp) -> str:
    """The multipliers, each below the run's error bound as ``|lambda| < bound``."""
    return ", ".join((f"{z.real:+.6g}" + (f"{z.imag:+.3g}i" if abs(z.imag) > 1e-12 else ""))
                     if fp.resolved(abs(z)) else f"modulus {fp.modulus_text(abs(z))}"
                     for z in fp.multipliers)


def _gait_rows(ours: str, progress: Progress) -> tuple[list[str], dict]:
    """The fixed points of the uncontrolled and of our gait, one table row each."""
    from certify.orbit.model import analyse_model

    from ..models import load_model

    rows = ["| controller | model | fixed point apex z* [m] | period [s] | nontrivial multipliers "
            "| spectral radius | verdict | FD check / step halving | Lyapunov LMI (exact) |",
            "|---|---|---|---|---|---|---|---|---|"]
    gaits = {}
    for name in ("none", ours):
        progress(f"  orbit of controller {name}")
        g = analyse_model(load_model("hopper", {"controller": name}))
        gaits[name] = g
        for label, fp in (("full (5-D apex map)", g.full), ("vertical subsystem (1-D)",
                                                             g.vertical)):
            if fp is None:
                continue
            full = fp is g.full
            cert = "-"
            if full:
                cert = g.certificate_word()
            fd = f"{g.fd_error:.1e} / {g.step_error:.1e}" if full else "-"
            rows.append(f"| {name} | {label} | {fp.x[0]:.9f} | {fp.period:.9f} | "
                        f"{_fmt_multipliers(fp)} | {fp.spectral_radius:.6g} | {fp.stability} | "
                        f"{fd} | {cert} |")
    return rows, gaits


def _basin(ours: str, g_ours, out: Path, progress: Progress, files: list[str]
           ) -> tuple[str, str]:
    """The sampled basin of our gait: (its paragraph, its one-line summary)."""
    from certify.orbit.basin import basin_map
    from certify.orbit.figures import plot_basin

    if not g_ours.full.converged:
        return "No fixed point of the controller: no basin map.", "no basin (no fixed point)"
    progress(f"  basin {BASIN_N}x{BASIN_N} of {ours} (all cores)")
    from symhop.models import load_model

    basin = basin_map(load_model("hopper", {"controller": ours}), g_ours.full.x, n=BASIN_N,
                      t_end=BASIN_T_END, progress=False)
    png = "orbit_basin.png"
    plot_basin(basin, out / png)
    files.append(png)
    counts = ", ".join(f"{k}: {v}" for k, v in basin.counts().items())
    text = (
        f"Basin of the `{ours}` gait: {BASIN_N} x {BASIN_N} drops from rest at 3.5 m with "
        f"tilt `(theta0, phi0)` in `[-1, 1]^2` rad, {BASIN_T_END:g} s each (the engine's "
        f"adaptive DOP853); a cell converges when the last sampled apex is within 1e-3 "
        f"(m, rad, rad/s) of the fixed point. Wall time **{basin.wall_time:.1f} s** "
        f"({basin.engine}; {basin.settings['cell_seconds_mean']:.3f} s of simulation per "
        f"cell). Outcomes: {counts}; {100 * basin.fraction_converged:.1f} % converge. "
        f"{basin.summary()}: a sampled estimate of the region of attraction, not a "
        "certificate. `low_hop` cells lost the gait: the last apex is below half the "
        "cycle's (the hopper ends up barely leaving the ground).\n\n"
        f"![{png}]({png})")
    return text, basin.summary()


def _sublevel(ours: str, g_ours, progress: Progress) -> str:
    """Sampled sublevel sets of the certified quadratic Lyapunov function ("" if none)."""
    lyap = g_ours.certificate
    if lyap is None or not lyap.passed:
        return ""
    from certify.orbit.roa import sublevel_estimate
    from symhop.models import load_model

    progress(f"  sampled sublevel set of {ours}")
    roa = sublevel_estimate(load_model("hopper", {"controller": ours}), g_ours.full.y, lyap.P,
                            radii=tuple(np.geomspace(0.01, 1.0, 7)), directions=16,
                            progress=False)
    cells = ", ".join(f"{r:.3g}: {w:.2g}" for r, w in zip(roa.radii, roa.worst_ratio))
    return (
        f"Lyapunov function of the `{ours}` cycle: `V(dy) = dy^T P dy` on the section "
        f"(chart {', '.join(g_ours.full.chart_names)}), `P` from the LMI and checked "
        f"exactly (`cond(P) = {lyap.condition:.3g}`, linearised decrease "
        f"`V(A dy) <= {lyap.contraction:.3g} V(dy)`, robust to `|dA|_2 < "
        f"{lyap.robust_to:.2g}`). Sampled sublevel sets of the *nonlinear* map "
        f"({roa.directions} random directions per radius, {roa.wall_time:.0f} s), worst "
        f"`V(P(y))/V(y)` by radius `sqrt(V)`: {cells}. Every sample with `sqrt(V) <= "
        f"{roa.radius:.3g}` maps strictly inside its level set: a sampled estimate, not "
        "a certified region of attraction (no bound on the map between samples).")


def _sweeps(ours: str, g_ours, out: Path, progress: Progress, files: list[str]) -> str:
    """The spectral radius against up to three gains ("" without a fixed point)."""
    if not g_ours.full.converged:
        return ""
    from certify.orbit.figures import plot_sweep
    from certify.orbit.model import param_sweep
    from symhop.models import load_model

    from ..hopper.params import PARAM_NAMES, HopperParams

    parts = []
    defaults = HopperParams()
    chosen: list[str] = [n for n in ("K_E", "Kd_theta", "Kp_theta") if n in PARAM_NAMES]
    chosen = chosen or [n for n in ("Gamma2", "Gamma11") if n in PARAM_NAMES]
    for pname in chosen[:3]:
        base = getattr(defaults, pname)
        values = np.linspace(0.25 * base, 2.5 * base, 10)
        progress(f"  sweep {pname} of {ours}")
        sw = param_sweep(load_model("hopper", {"controller": ours}), pname, values,
                         progress=False)
        png = f"orbit_sweep_{pname}.png"
        plot_sweep(sw, out / png, default=base)
        files.append(png)
        cells = ", ".join(f"{v:g}: {r:.3g}" for v, r in zip(sw.values, sw.spectral_radius))
        parts.append(f"- `{pname}` ({sw.wall_time:.1f} s): spectral radius {cells}\n\n"
                     f"![{png}]({png})")
    return ("Spectral radius of the apex map against a gain from 0.25 to 2.5 times "
            "its default (the others at their defaults), one Newton solve per value, "
            "run on all cores (`symhop sweep param --controller symhop --name NAME "
            "--values LO:HI:N`):\n\n"
            + "\n\n".join(parts))


METHOD = (
    "The gait is a fixed point of the return map on the apex section (`zdot` falling "
    "through 0 in flight). Its Jacobian: each mode's state-transition matrix is "
    "integrated with the flow (variational equations, by the simulator's own engine and "
    "error control), each event contributes its saltation matrix "
    "`S = dR + (f+ - dR f-) dg / (dg f-)` (a bag of simultaneous guards is chained "
    "through the intermediate modes in every order; the map is declared differentiable "
    "only if all orders agree), and the section projection `I - f ds/(ds f)` removes "
    "the trivial multiplier. Newton uses that Jacobian; the `FD check` column is "
    "`max|A - A_fd| / max(1, max|A|)` against central differences of the same map (the "
    "FD error and the variational equations' error together), `step halving` is "
    "`max|A - A'|` against the map recomputed at `rtol / 100` (how far the computed "
    "linearisation is from that of the exact flow); the multipliers are accurate to "
    "about that, and one below that error bound (`max(max |d lambda|, n max |dA|)`) is "
    "given as `|lambda| < bound`. Reproduce with "
    "`symhop orbit --controller NAME` (`--json` for data).\n\n")


def _uncontrolled(none) -> str:
    """What the uncontrolled hopper's cycle is (neutral vertically, unstable in tilt)."""
    text = ("\n\nUncontrolled hopper: the vertical subsystem (`theta = phi = thetadot = phidot "
            "= 0`, invariant, flight and four-leg modes) has multiplier "
            f"{none.vertical.multipliers[0].real:.12f}" if none.vertical is not None else "")
    return text + (
        ": a continuum of cycles (every drop height is one), neutral, not asymptotically "
        "stable. In the full model the same cycle has pitch and roll multipliers "
        f"{abs(none.full.multipliers[0]):.4g} and {abs(none.full.multipliers[1]):.4g}: a small "
        "tilt grows that many times per hop (each axis' pair of multipliers has product 1, "
        "the flow being Hamiltonian). The trivial multiplier of `none` is 1 only to "
        f"{abs(none.full.trivial - 1):.0e} because 1 is a double eigenvalue of the monodromy "
        "matrix (a Jordan block: the period changes with the energy); the sharper check "
        f"`|M f - f| / |f|` is {none.full.flow_invariance:.0e}.\n\n")


def build(out: Path, progress: Progress) -> Section:
    ours = "symhop" if "symhop" in CONTROLLERS else "paper"
    rows, gaits = _gait_rows(ours, progress)
    g_ours, none = gaits[ours], gaits["none"]
    files: list[str] = []
    basin_text, basin_line = _basin(ours, g_ours, out, progress, files)
    roa_text = _sublevel(ours, g_ours, progress)
    sweep_text = _sweeps(ours, g_ours, out, progress, files)
    text = METHOD + "\n".join(rows) + _uncontrolled(none)
    if ours != "symhop":
        text += ("The `symhop` controller is not registered yet: the basin below is of the "
                 f"`{ours}` controller.\n\n")
    text += (roa_text + "\n\n" if roa_text else "") + basin_text
    text += "\n\n" + sweep_text if sweep_text else ""
    fp, none_fp = g_ours.full, none.full
    tilt = max(abs(z) for z in none_fp.multipliers[:2]) if none_fp.converged else float("nan")
    summary = (
        f"`{ours}` gait: apex {fp.x[0]:.4f} m, period {fp.period:.4f} s, **{fp.stability}** "
        f"(spectral radius of the apex map {fp.spectral_radius:.3g}); Lyapunov LMI: "
        f"{g_ours.certificate_word()}. Uncontrolled hopper: {none_fp.stability}, a small tilt "
        f"grows {tilt:.3g} times per hop. Basin ({BASIN_N} x {BASIN_N} tilts up to 1 rad): "
        f"{basin_line}.\n\n![orbit_basin.png](orbit_basin.png)")
    findings = (
        Finding(f"The {ours} gait is an asymptotically stable cycle",
                f"{fp.stability}: spectral radius {fp.spectral_radius:.3g}; LMI "
                f"{g_ours.certificate_word()}", "orbit.md"),
        Finding("Uncontrolled hopper: the hopping cycle", f"{none_fp.stability}: tilt grows "
                f"{tilt:.3g}x per hop", "orbit.md"),
    )
    return Section("Orbital stability of the gait", text, files, summary, findings)
