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
#: the tilt beyond which the flight section z = z0 + 0.01 m lies below the first leg's
#: touchdown (l |theta| + d |phi| > 0.01 m): every tile there fails before the section
SECTION_LIMIT = 0.04
#: the hopper on the events path: (label, law overrides, half-width, boxes per side)
EVENTS_RUNS: tuple[tuple[str, dict[str, float], float, int], ...] = (
    ("The default gait", {}, 1e-6, 1),
    ("`Kd_phi = 0.0065` (spectral radius 0.93)", {"Kd_phi": 0.0065}, 1e-6, 2))
#: zoo models on the events path, DP through the variational lift: (model, half-width,
#: boxes per side, half-width of an axis box of the chart chained into the core or 0,
#: its tiles along the widest side)
ZOO_RUNS: tuple[tuple[str, float, int, float, int], ...] = (
    ("van_der_pol", 1.0, 100, 0.0, 0), ("compass_gait", 2e-3, 4, 1e-3, 4))
# docs/certified-gait.md: the largest r proven, and how
LONG_RUN = ("6e-4 (2 x 2 tiles of half-width 3e-4 chained into the same core in 2 "
            "returns, 22 min wall at load ~10 on 2 cores; `symhop verify` 23 min)")


def _plot(basin, hop, drops_r: float, drop_samples, path: Path) -> None:
    """The proven set over the sampled basin.  Top left: the sampled basin over
    [-1, 1]^2 with the goal square and the proven square (far smaller than a pixel
    there: marked).  Top right: the proven square zoomed, every tile (green: chained into
    S, red: not proven) and the plain-simulation drops (a check, not part of the proof).
    Bottom: the radii on one log axis (proven, the flight section's limit, the goal, the
    sampled basin), so the gap between them reads at a glance.  The title states the
    proven radius: the distance from upright to the nearest unproven tile, exactly
    (:func:`certify.region.shards.proven_radius`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    proven = _proven_radius(hop)
    sampled = basin.radius_estimate()
    fig = plt.figure(figsize=(12, 7.6))
    grid = fig.add_gridspec(2, 2, height_ratios=[5, 1.05], hspace=0.55)
    ax, az, ar = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1]), \
        fig.add_subplot(grid[1, :])
    ok = basin.outcome == "converged"
    tt, pp = np.meshgrid(basin.x, basin.y, indexing="xy")
    ax.scatter(tt[ok], pp[ok], s=30, c="tab:green", label="sampled: converges")
    ax.scatter(tt[~ok], pp[~ok], s=30, c="tab:gray", marker="x", label="sampled: does not")
    ax.add_patch(plt.Rectangle((-GOAL_R, -GOAL_R), 2 * GOAL_R, 2 * GOAL_R, fill=False,
                               ls="--", ec="tab:blue", label=f"goal |theta0|, |phi0| <= {GOAL_R}"))
    ax.plot([0], [0], "r*", ms=12, label=f"proven |theta0|, |phi0| <= {proven:.3g} "
                                          "(zoomed on the right)")
    ax.set_xlabel("theta0 [rad]")
    ax.set_ylabel("phi0 [rad]")
    ax.set_title(f"sampled basin: {BASIN_N} x {BASIN_N} drops from 3.5 m (simulation)")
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
                         "converge (not part of the proof)")
        az.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=8)
    lim = 1.3 * drops_r
    az.set_xlim(-lim, lim)
    az.set_ylim(-lim, lim)
    az.set_aspect("equal")
    links = max((len(c["links"]) for c in hop.proven_tiles), default=0)
    az.set_title(f"zoom: {len(hop.proven_tiles)} of {len(hop.chains)} drop tiles chained "
                 f"into S (<= {links} returns)")
    az.set_xlabel("theta0 [rad]")
    az.set_ylabel("phi0 [rad]")
    # ticks of 1e-4 rad written out in full ran into each other
    az.ticklabel_format(style="sci", axis="both", scilimits=(0, 0))
    marks = [(proven, "tab:green", f"proven {proven:.2g}"),
             (SECTION_LIMIT, "tab:orange", f"flight section limit ~{SECTION_LIMIT:g}"),
             (GOAL_R, "tab:blue", f"goal {GOAL_R:g}")]
    if sampled is not None:
        marks.append((sampled, "tab:gray", f"sampled basin {sampled:.2g}"))
    for k, (r, colour, text) in enumerate(marks):
        if r > 0:
            ar.axvline(r, color=colour, lw=3)
            ar.annotate(text, (r, 0.75 - 0.5 * (k % 2)), xytext=(5, 0),
                        textcoords="offset points", color=colour, fontsize=9, va="center",
                        bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1})
    if proven > 0:
        ar.axvspan(1e-5, proven, color="tab:green", alpha=0.25)
    ar.set_xscale("log")
    ar.set_xlim(1e-5, 2.0)
    ar.set_yticks([])
    ar.set_xlabel("max(|theta0|, |phi0|) [rad], log scale")
    ar.set_title("radii: proven (ball arithmetic) against the goal and the sampled basin",
                 fontsize=10)
    word = "" if hop.certified else " (core NOT certified: nothing proven)"
    fig.suptitle(f"symhop gait: every level drop from 3.5 m with |theta0|, |phi0| <= "
                 f"{proven:.3g} rad proven to converge{word}", fontsize=13)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def _proven_radius(hop) -> float:
    """The proven square's half-width about upright (0 when the core is not certified)."""
    from certify.region.shards import proven_radius

    if not hop.certified or hop.drops is None or not hop.chains:
        return 0.0
    return float(proven_radius(hop.chains, hop.drops))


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
        + _hopper_text(hop, hop_ok, hop_why, samples, drop_samples) + "\n\n"
        + _events_path(progress) + "\n\n" + _zoo_events(progress) +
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
    from certify.region.contact_map import ContactRegion
    from certify.region.sampling import sample_region

    from ..models import load_model

    progress("  hopper: core box and drop chains (ball arithmetic, ~10 minutes)")
    w = HOPPER_HALF
    spec = load_model("hopper", {"controller": "symhop"})
    problem = ContactRegion.of(spec)  # the legs as unilateral contacts
    gait = analyse_model(spec, check_fd=False, check_step=False, certify=False,
                         subsystems=False)
    y = np.asarray(gait.full.y, dtype=float)
    lower, upper = problem.drops(DROPS_R, {"height": 3.5})  # the level drops from 3.5 m
    plan = ChainPlan(lower, upper, (1, 1, 1, 1, 1), min_side=0.5)
    hop = certify_region(problem, list(y - w), list(y + w), [1] * 5,
                         norm_matrix(np.asarray(gait.full.jacobian, dtype=float)),
                         workers=2, progress=False, drops=plan)
    hop_ok, hop_why = verify_region(hop.as_dict(), workers=2, progress=False)
    progress("  1000 random starts in S and 1000 drops (plain simulation)")
    samples = sample_region(spec, y, y - w, y + w, n=1000)
    drop_samples = sample_region(spec, y, np.array(plan.lower), np.array(plan.upper),
                                 n=1000)
    progress(f"  sampled basin {BASIN_N}x{BASIN_N} for the figure")
    basin = basin_map(spec, gait.full.x, n=BASIN_N, t_end=12.0, progress=False)
    return hop, hop_ok, hop_why, samples, drop_samples, basin


def _events_path(progress: Progress) -> str:
    """The hopper on the generic path: S a parallelepiped ``y* + L [-r, r]^5`` of the
    float Jacobian's real Jordan basis ``L``, every event a section or a window."""
    from ..models import load_model

    lines = []
    for label, law, half, boxes in EVENTS_RUNS:
        progress(f"  hopper on the events path, {law or 'default gait'} (compiled interval steps)")
        spec = load_model("hopper", {"controller": "symhop"}, overrides=law)
        lines.append(f"{label}: " + _core_line(spec, half, boxes))
    return ("**Hopper on the events path** (`symhop orbit --controller symhop "
            "--certify-region --region-path events`): `S = y* + L [-r, r]^5` with `L` the "
            "float Jacobian's real Jordan basis; the four lift-offs cross in one window "
            "with their cascades. " + ". ".join(lines) + ".")


def _zoo_events(progress: Progress) -> str:
    """Zoo cores on the generic path, ``DP`` through the variational lift."""
    from ..models import load_model

    lines = []
    for name, half, boxes, chart, tiles in ZOO_RUNS:
        progress(f"  {name} on the events path (variational lift, compiled interval steps)")
        lines.append(f"`{name}`: " + _core_line(load_model(name), half, boxes, chart, tiles))
    return ("**Zoo cycles on the events path** (`symhop orbit --model NAME "
            "--certify-region --region-half R --region-boxes N`), `DP` enclosed through the "
            "model's variational lift (`docs/region-events.md`). " + ". ".join(lines) + ".")


def _core_line(spec, half: float, boxes: int, chart: float = 0.0, tiles: int = 0) -> str:
    """Certify, verify and sample the events-path core ``|z|_inf <= half`` of ``spec``
    (``boxes`` per side), and the axis box ``|y - y*|_inf <= chart`` of the chart chained
    into it (``tiles`` along the widest side of the box of ``z`` that holds it; none if
    ``chart`` is 0), on 2 workers: one sentence of results."""
    from certify.orbit.model import analyse_model
    from certify.region import certify_region, verify_region
    from certify.region.chain import chart_plan
    from certify.region.hybrid_map import HybridRegion
    from certify.region.hybrid_sampling import sample_boxes, sample_chains

    fp = analyse_model(spec, check_fd=False, check_step=False, certify=False,
                       subsystems=False).full
    problem = HybridRegion.at_cycle(spec, fp)
    k = len(problem.centre)
    plan = None if not chart else chart_plan(problem.basis, [-chart] * k, [chart] * k, tiles,
                                             max_links=24, min_side=1 / tiles, shrink=1.0)
    res = certify_region(problem, [-half] * k, [half] * k, [boxes] * k, np.eye(k),
                         workers=2, progress=False, drops=plan)
    ok, _ = verify_region(res.as_dict(), workers=2, progress=False)
    smp = (sample_boxes(spec, problem, res.boxes, 1000) if res.certified
           else {"inside": 0, "samples": 0})
    tail = ""
    if plan is not None:
        chk = (sample_chains(spec, problem, res.chains, plan, 1000, res.region) if res.drops_ok
               else {"inside": 0, "samples": 0})
        links = max((len(c["links"]) for c in res.proven_tiles), default=0)
        tail = (f"; the axis box `+-{chart:g}` of the chart `({', '.join(problem.chart)})` "
                f"{'converges' if res.drops_ok else 'is NOT proven'}: "
                f"{len(res.proven_tiles)} tiles chained into the core, or into tiles of a "
                f"lower wave, in <= {links} returns "
                f"({res.outside_tiles} of {len(res.chains)} tiles of the box of `z` that "
                f"holds it outside it, {res.chain_seconds:.0f} s), verified with the core; "
                f"{chk['inside']} of {chk['samples']} float return maps from random starts "
                "in it follow their tile's chain")
    return (f"`+-{half:g}` in `z` ({boxes ** k} box{'es' if boxes ** k > 1 else ''}, DP by "
            f"{'the variational lift' if problem.dp_method == 'variational' else 'C^1 Lohner'}"
            f"), {'CERTIFIED' if res.certified else 'NOT certified'} ({res.reason}), "
            f"`|T {res.bounded} T^-1|_inf <= {res.contraction:.4g}`, {res.seconds:.0f} s on 2 "
            f"workers; `symhop verify`: {'verified' if ok else 'REJECTED'}; float return maps "
            f"(not part of the proof): {smp['inside']} of {smp['samples']} inside every "
            "stated enclosure" + tail)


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
        f"r = {LONG_RUN} (the command is in `docs/certified-gait.md`). A larger set "
        "runs in shards (`symhop orbit --certify-region --region-shard I/N`, one "
        "certificate each, resumable, on local processes or a Dask scheduler) that "
        "`symhop verify --merge` checks and joins. Tiles beyond about "
        f"{SECTION_LIMIT:g} rad fail at any width, in under a CPU-second each, before "
        "the flight section (which lies below the first leg's touchdown there; "
        "`bench/bench_region_drops.py tiles`). The enclosures "
        "are tight where the map is because the set first crosses a flight section just "
        "above the ground, so a spread of apex heights does not become a spread of phases "
        "through the stance (5-D box +-3e-6: image 1.15e-8, true 1.0e-8; without the "
        "section 1.9e-6; `bench/region_diagnosis.py --enclose`). What limits r "
        "is a drop tile's first return: its touchdown windows decide the legs' "
        "contact statuses on the whole set, which fails for a tile of half-width 1e-3, "
        "and its image is still about 110 w^2 wide in z (true: at most 7.5e-4 w^2) "
        "(`bench/region_diagnosis.py`). At half-width 3e-4, r = 0.3 would take about "
        "1e6 tiles.")
