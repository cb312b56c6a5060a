"""Report section: rigorous regions of attraction (certify.region, docs/certified-gait.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import Finding, Progress, Section

ORDER = 55

VDP_HALF = 0.01
VDP_BOXES = 4
HOPPER_HALF = 1e-4  # the contracting core S: one 5-D box (docs/certified-gait.md)
DROPS_R = 3e-4  # level drops chained into S, one tile (docs: a larger r in a longer run)
BASIN_N = 11
GOAL_R = 0.3
# docs/certified-gait.md: the largest r proven, and how
LONG_RUN = ("6e-4 (2 x 2 tiles of half-width 3e-4 chained into the same core in 2 "
            "returns, 22 min wall at load ~10 on 2 cores; `symhop verify` 23 min)")


def _plot(basin, hop, drops_r: float, drop_samples, path: Path) -> None:
    """Left: the sampled basin over [-1, 1]^2 with the goal square; the certified drop
    square is far smaller than a pixel there, so it is marked and drawn again in the
    right panel, zoomed to it: every tile (green: chained into S, red: not proven) and
    the plain-simulation drops (a check, not part of the proof)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, az) = plt.subplots(1, 2, figsize=(11.5, 5.8))
    ok = basin.outcome == "converged"
    tt, pp = np.meshgrid(basin.x, basin.y, indexing="xy")
    ax.scatter(tt[ok], pp[ok], s=30, c="tab:green", label="sampled: converges")
    ax.scatter(tt[~ok], pp[~ok], s=30, c="tab:gray", marker="x", label="sampled: does not")
    ax.add_patch(plt.Rectangle((-GOAL_R, -GOAL_R), 2 * GOAL_R, 2 * GOAL_R, fill=False,
                               ls="--", ec="tab:blue", label=f"goal |theta0|, |phi0| <= {GOAL_R}"))
    word = "proven" if hop.drops_ok else "NOT proven"
    ax.plot([0], [0], "r*", ms=12, label=f"certified drops |theta0|, |phi0| <= {drops_r:g} "
                                          f"({word}; zoomed on the right)")
    ax.set_xlabel("theta0 [rad]")
    ax.set_ylabel("phi0 [rad]")
    ax.set_title("symhop gait: sampled basin (11 x 11 drops from 3.5 m)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8)
    for c in hop.chains:
        (t0, t1), (p0, p1) = c["box"][1], c["box"][2]
        good = hop.certified and "error" not in c
        az.add_patch(plt.Rectangle((t0, p0), t1 - t0, p1 - p0, alpha=0.35, ec="k",
                                   fc="tab:green" if good else "tab:red"))
    if drop_samples is not None:
        starts = drop_samples.starts[:, 1:3]
        az.scatter(starts[:, 0], starts[:, 1], s=2, c="k",
                   label=f"{drop_samples.n} random drops simulated: {drop_samples.passed} "
                         "converge")
        az.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=8)
    lim = 1.3 * drops_r
    az.set_xlim(-lim, lim)
    az.set_ylim(-lim, lim)
    az.set_aspect("equal")
    links = max((len(c["links"]) for c in hop.proven_tiles), default=0)
    az.set_title(f"zoom: drop tiles chained into S (<= {links} hops)")
    az.set_xlabel("theta0 [rad]")
    az.set_ylabel("phi0 [rad]")
    # ticks of 1e-4 rad written out in full ran into each other
    az.ticklabel_format(style="sci", axis="both", scilimits=(0, 0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def sample_vdp(lo: float, hi: float, n: int = 1000, seed: int = 14) -> float:
    """Plain simulation of ``n`` random starts ``(x, 0)``, ``x`` uniform in ``[lo, hi]``:
    the largest gap in polar radius to the cycle after 8 periods (a check, not a proof)."""
    from scipy.integrate import solve_ivp

    x0 = np.random.default_rng(seed).uniform(lo, hi, n)

    def f(t: float, s: np.ndarray) -> np.ndarray:
        x, y = s[:n], s[n:]
        return np.concatenate([y, (1 - x * x) * y - x])

    period = 6.663286859323
    cyc = solve_ivp(f, [0, period], np.concatenate([np.full(n, 0.5 * (lo + hi)),
                                                    np.zeros(n)]),
                    rtol=1e-10, atol=1e-12, dense_output=True)
    # the cycle is star-shaped about the origin: compare polar radii at equal angles
    ring = cyc.sol(np.linspace(0, period, 20000))[[0, n]]
    ang, rad = np.arctan2(ring[1], ring[0]), np.hypot(ring[0], ring[1])
    order = np.argsort(ang)
    end = solve_ivp(f, [0, 8 * period], np.concatenate([x0, np.zeros(n)]), rtol=1e-10,
                    atol=1e-12).y[:, -1]
    a_end, r_end = np.arctan2(end[n:], end[:n]), np.hypot(end[:n], end[n:])
    ref = np.interp(a_end, ang[order], rad[order], period=2 * np.pi)
    return float(np.max(np.abs(r_end - ref)))

def build(out: Path, progress: Progress) -> Section:
    from certify.region import VanDerPol, certify_region, verify_region
    from certify.region.problems import vdp_crossing_guess

    progress("  van der pol region (ball arithmetic)")
    x_star = vdp_crossing_guess(1.0)
    vdp = certify_region(VanDerPol(), [x_star - VDP_HALF], [x_star + VDP_HALF], [VDP_BOXES],
                         np.eye(1), workers=2, progress=False)
    ok, why = verify_region(vdp.as_dict(), workers=2, progress=False)
    progress("  1000 random starts in the Van der Pol region (plain simulation)")
    far = sample_vdp(x_star - VDP_HALF, x_star + VDP_HALF)
    hop, hop_ok, hop_why, samples, drop_samples, basin = _hopper(out, progress)
    png = "region_basin.png"
    _plot(basin, hop, DROPS_R, drop_samples, out / png)
    text = (
        "Rigorous regions of attraction, computed in python-flint `arb` ball arithmetic "
        "from the CasADi tapes (validated Taylor steps, C^1 Lohner/QR enclosures, enclosed "
        "section crossings and contact windows; `docs/certified-gait.md`): a core S by "
        "contraction of the return map, and a further set by chains of C^0 enclosures "
        "into S.\n\n"
        f"**Van der Pol, mu = 1 (known answer).** `S = x* +- {VDP_HALF}` on `y = 0` "
        f"(`x* = {x_star:.10f}`), {VDP_BOXES} boxes: "
        f"{'CERTIFIED' if vdp.certified else 'NOT certified'} ({vdp.reason}); "
        f"`|DP| <= {vdp.contraction:.3g}` on S, {vdp.seconds:.0f} s on 2 workers; "
        f"`symhop verify`: {'verified' if ok else 'REJECTED'} ({why}). 1000 random "
        f"starts in S, simulated 8 periods (scipy, not part of the proof): largest "
        f"gap to the cycle (polar radius at equal angle) {far:.1e}.\n\n"
        + _hopper_text(hop, hop_ok, hop_why, samples, drop_samples) +
        f"\n\n![{png}]({png})\n\n"
        f"Sampled basin ({BASIN_N} x {BASIN_N} drops, simulation, not a proof): "
        f"{100 * basin.fraction_converged:.0f} % of `[-1, 1]^2` converge.")
    summary = (f"Van der Pol: neighbourhood certified (|DP| <= {vdp.contraction:.3g}); "
               f"hopper: core box +-{HOPPER_HALF:g} (5-D) "
               f"{'certified' if hop.certified else 'NOT certified'} ({hop.seconds:.0f} s); level "
               f"drops with tilt <= {DROPS_R:g} rad {'proven' if hop.drops_ok else 'NOT proven'} "
               f"to converge (chains, {hop.chain_seconds:.0f} s); goal r = {GOAL_R} rad not "
               "reached.")
    findings = (
        Finding("rigorous region of attraction of Van der Pol (known answer)",
                "certified" if vdp.certified else "not certified", "region.md"),
        Finding(f"rigorous region of attraction of the symhop gait (box +-{HOPPER_HALF:g})",
                "certified" if hop.certified else "not certified", "region.md"),
        Finding(f"certified region holds every level drop with tilt <= {GOAL_R} rad",
                f"not reached: r = {DROPS_R:g} rad proven" if hop.drops_ok else
                "not reached", "region.md"),
    )
    return Section("Certified regions of attraction", text, [png], summary, findings)


def _hopper(out: Path, progress: Progress) -> tuple:
    """The core S, the drops chained into it, its verification, the plain-simulation
    checks and the sampled basin (for the figure)."""
    from certify.orbit.basin import basin_map
    from certify.orbit.model import analyse_model
    from certify.region import certify_region, verify_region
    from certify.region.certificate import norm_matrix
    from certify.region.chain import ChainPlan
    from certify.region.hopper_map import HopperRegion
    from certify.region.sampling import sample_hopper_region

    from ..hopper import build_hopper, make_controller

    progress("  hopper: core box and drop chains (ball arithmetic, ~10 minutes)")
    w = HOPPER_HALF
    hopper = build_hopper(controller=make_controller("symhop"))
    from ..models import load_model

    spec = load_model("hopper", {"controller": "symhop"})
    gait = analyse_model(spec, check_fd=False, check_step=False, certify=False,
                         subsystems=False)
    y = np.asarray(gait.full.y, dtype=float)
    plan = ChainPlan((3.5, -DROPS_R, -DROPS_R, 0.0, 0.0), (3.5, DROPS_R, DROPS_R, 0.0, 0.0),
                     (1, 1, 1, 1, 1), min_side=0.5)
    hop = certify_region(HopperRegion(), list(y - w), list(y + w), [1] * 5,
                         norm_matrix(np.asarray(gait.full.jacobian, dtype=float)),
                         workers=2, progress=False, drops=plan)
    hop_ok, hop_why = verify_region(hop.as_dict(), workers=2, progress=False)
    progress("  1000 random starts in S and 1000 drops (plain simulation)")
    samples = sample_hopper_region(hopper, y, y - w, y + w, n=1000)
    drop_samples = sample_hopper_region(hopper, y, np.array(plan.lower),
                                        np.array(plan.upper), n=1000)
    progress(f"  sampled basin {BASIN_N}x{BASIN_N} for the figure")
    basin = basin_map(spec, gait.full.x, n=BASIN_N, t_end=12.0, progress=False)
    return hop, hop_ok, hop_why, samples, drop_samples, basin


def _hopper_text(hop, hop_ok: bool, hop_why: str, samples, drops) -> str:
    links = max((len(c["links"]) for c in hop.proven_tiles), default=0)
    widest = ""
    box = hop.boxes[0]
    if "dp" in box:
        widths = [float.fromhex(e[1]) - float.fromhex(e[0]) for row in box["dp"] for e in row]
        widest = f" The widest entry of its `DP` enclosure is {max(widths):.2g} wide."
    return (
        f"**Hopper, `symhop` law.** Core S: one box of half-width {HOPPER_HALF:g} in all "
        f"five apex coordinates around the fixed point: "
        f"{'CERTIFIED' if hop.certified else 'NOT certified'} ({hop.reason}), "
        f"{hop.seconds:.0f} s; `|T DP T^-1|_inf <= {hop.contraction:.3g}` (the float "
        f"spectral radius is 0.003).{widest} Every level drop from 3.5 m with |theta0|, "
        f"|phi0| <= {DROPS_R:g} rad is {'PROVEN' if hop.drops_ok else 'NOT proven'} to "
        f"converge: {len(hop.proven_tiles)} of {len(hop.chains)} tiles of the drop square "
        f"are chained into S in <= {links} hops by C^0 enclosures "
        f"({hop.chain_seconds:.0f} s on 2 workers). `symhop verify`: "
        f"{'verified' if hop_ok else 'REJECTED'} ({hop_why}). Plain simulation (not part "
        f"of the proof): {samples.passed} of {samples.n} random starts in S and "
        f"{drops.passed} of {drops.n} random drops in the square converge (worst last-apex "
        f"/ start distance ratio {samples.worst_ratio:.1g} and {drops.worst_ratio:.1g}). "
        f"The goal (every level drop with |theta0|, |phi0| <= {GOAL_R}) is NOT reached. "
        f"This page's run proves r = {DROPS_R:g} in minutes; a longer run proves "
        f"r = {LONG_RUN} (the command is in `docs/certified-gait.md`). The enclosures "
        "are tight where the map is because the set first crosses a flight section just "
        "above the ground, so a spread of apex heights does not become a spread of phases "
        "through the stance (5-D box +-3e-6: image 1.15e-8, true 1.0e-8; without the "
        "section 1.9e-6; `bench/region_diagnosis.py --enclose`). What limits r "
        "is a drop tile's first return: its touchdown windows decide the legs' "
        "contact statuses on the whole set, which fails for a tile of half-width 1e-3, "
        "and its image is still about 110 w^2 wide in z (true: at most 7.5e-4 w^2) "
        "(`bench/region_diagnosis.py`). At half-width 3e-4, r = 0.3 would take about "
        "1e6 tiles.")
