"""Report section: exact SOS certificates and refutations of the paper's Lyapunov claims."""

from __future__ import annotations

import time
from pathlib import Path

from ..hopper import HopperParams, build_hopper, make_controller
from . import Finding, Progress, Section
from .any_model import certificates_check as check_model  # noqa: F401 (runs on any --model)
from .any_model import certificates_section as build_model  # noqa: F401

ORDER = 40
CERT = "certificate_paper_sos.json"
COLUMNS = ("positivity V1", "decrease V1", "positivity V2", "decrease V2", "jump V1", "jump V2",
           "mode left")


#: the section's page (``str.format`` fields: the counts, times, tables)
TEXT = """
`symhop certify --controller paper --cone sos --out {CERT}` on the literal paper law
(psi = sign, small-angle kinematics, default parameters), every contact set and psi branch,
closed loops extracted exactly from the CasADi graphs (`certify.symbolic`). A claim is
**certified** only when an exact rational SOS identity and an exact LDL^T proof of its Gram
matrices hold, **refuted** only with an exact rational counterexample, otherwise
**undecided** (with the reason). Totals: {certified} certified,
{refuted} refuted, {undecided} undecided, {vacuous} vacuous
(a proof that says nothing: constant function or no witness point of its set), in {total:.1f} s
({convert_time:.1f} s extraction). `symhop verify {CERT}` rebuilds the model the file names,
requires its system, functions and claims to match, and re-checks every proof in exact
arithmetic without a solver: **{verified}** in {t_verify:.1f} s.

What holds and what does not:

* Flight: `V1dot = V2dot = 0` identically, so only non-strict decrease
  ([model notes](../docs/model.md) item 4), and the mode is left (`W` quadratic with
  `Wdot <= -1/100`, since `zddot = -g`).
* Stance, literal law: the decrease claims of eqs 22/25 and 33/34 are **refuted in every
  contact mode we could decide**, with exact points of the physically valid domain
  (constraints included) where `V1dot > 0` or `V2dot > 0`. The reason is the closed loop
  itself: with four legs the 1/2 factors of eq 12 give `sum_i u_i = 2 u_LC`, so the spring
  terms are not cancelled but reversed, and the angle couplings of eq 21 stay:

{loops}

* Lift-off ("mode left") is **not certified** where psi = -1 and three or four legs touch:
  the closed loop has an equilibrium inside the domain (with four legs: each compressed by
  `M g/(4k)`, at rest, `V < V*`), so a trajectory starting there never lifts off. The
  paper's proof never shows that stance ends; here it provably need not.
* Bounds on `{{V2 <= {level:.4g}}}`: no sublevel set of V2 is a certified invariant set
  in stance (decrease refuted), so stroke/compression bounds are only refuted there (exact
  points of the sublevel set and domain with `|u_i| > u_max` or compression past `c_max`).

Decrease and lift-off claims of flight, all legs (psi = -1) and one leg:

{reasons}

Per mode (jump = non-increase across every guard out of the mode; trivial here, identity
resets and one function for all modes):

{rows}
"""


def _mode_rows(res) -> list[str]:
    """One table row per mode: the verdict per claim column and the bounds' tally."""
    rows = ["| mode | " + " | ".join(COLUMNS) + " | bounds c/r/u |",
            "|---" * (len(COLUMNS) + 2) + "|"]
    for mode, row in res.table().items():
        bounds = row.get("bounds", "").split()
        tally = "/".join(str(sum(b.endswith(s) for b in bounds))
                         for s in ("certified", "refuted", "undecided"))
        cell = mode.replace("|", "\\|")  # a mode name holds '|': escape it in the table
        rows.append(f"| `{cell}` | " + " | ".join(row.get(c, "-") for c in COLUMNS)
                    + f" | {tally} |")
    return rows


def _stance(res, kind: str) -> str:
    """The verdicts of one kind of claim over the stance modes, counted."""
    got = [str(r.status) for r in res.run.results
           if r.condition.kind == kind and not r.condition.mode.startswith("flight")]
    words = ("certified", "refuted", "undecided", "vacuous")
    return ", ".join(f"{sum(g == w for g in got)} {w}" for w in words
                     if w != "vacuous" or w in got) + f" of {len(got)} stance claims"


def build(out: Path, progress: Progress) -> Section:
    from certify.sos.files.certificate import write_certificate
    from certify.sos.files.verify import verify_file
    from certify.sos.models.claims import certify_claims as certify_hopper

    hopper = build_hopper(HopperParams(), make_controller("paper", "sign"))
    start = time.perf_counter()
    res = certify_hopper(hopper, cone="sos", progress=lambda m: progress(f"  {m}"))
    total = time.perf_counter() - start
    write_certificate(res.run.certificate(), out / CERT)
    t0 = time.perf_counter()
    ver = verify_file(out / CERT)
    t_verify = time.perf_counter() - t0
    counts = res.run.counts()
    ps = res.run.system
    names = ps.state_names
    loops = []
    for name in ("l1+l2+r1+r2|energy+", "l1+l2+r1+r2|energy-"):
        flow = ps.mode(name).flow
        loops.append(f"* `{name}`: zddot = `{flow[3].to_text(names)}`, thetaddot = "
                     f"`{flow[4].to_text(names)}`, phiddot = `{flow[5].to_text(names)}`")
    key = [r for r in res.run.results if r.condition.kind in ("decrease", "leave")
           and r.condition.mode in ("flight|energy-", "l1+l2+r1+r2|energy-", "l1|energy-")]
    reasons = "\n".join(f"* `{r.condition.id}`: **{r.status}**: {r.reason}" for r in key)
    verified = "accepted" if ver.ok else "REJECTED"
    text = TEXT.format(CERT=CERT, certified=counts["certified"], refuted=counts["refuted"],
                       undecided=counts["undecided"], vacuous=counts["vacuous"], total=total,
                       convert_time=res.convert_time, verified=verified, t_verify=t_verify,
                       loops="\n".join(loops), level=float(res.level), reasons=reasons,
                       rows="\n".join(_mode_rows(res)))

    summary = (f"The paper's Lyapunov claims on the literal law (psi = sign), every contact "
               f"mode and branch, decided by exact SOS proofs or exact counterexamples: "
               f"**{counts['certified']} certified, {counts['refuted']} refuted, "
               f"{counts['undecided']} undecided, {counts.get('vacuous', 0)} vacuous**. "
               f"Decrease in stance: {_stance(res, 'decrease')}; "
               f"stance left in finite time: {_stance(res, 'leave')}. `symhop verify {CERT}`: "
               f"{verified} without a solver in {t_verify:.1f} s.")
    findings = (
        Finding("V1dot <= 0 and V2dot <= 0 in stance (eqs 22/25, 33/34)", _stance(res, "decrease"),
                "certificates.md"),
        Finding("Stance ends (implicit in the proof)", _stance(res, "leave"), "certificates.md"),
    )
    return Section("Certificates: the paper's Lyapunov claims, proven or refuted exactly",
                   text, [CERT], summary, findings)
