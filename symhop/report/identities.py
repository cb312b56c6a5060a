"""Report section: the exact audit of the paper's printed identities, mode by mode."""

from __future__ import annotations

import json
from pathlib import Path

from ..io import write_text
from . import Finding, Progress, Section

ORDER = 30

RUNS: tuple[tuple[str, str], ...] = (("small", "sign"), ("exact", "sign"), ("small", "sat"))


def _where(audit, key: str) -> str:
    """Which mode labels have which status, for one claim (computed from the verdicts)."""
    from symhop.verdict import Verdict

    parts = []
    for status in Verdict:
        cells = sorted({(v.label, v.branch) for v in audit.verdicts
                        if v.claim == key and v.status is status})
        if not cells:
            continue
        labels = sorted({lab for lab, _ in cells})
        total = len([v for v in audit.verdicts if v.claim == key])
        parts.append(f"{status.value} in {len(cells)}/{total} cells "
                     f"(modes {', '.join(map(str, labels))})")
    return "; ".join(parts)


def _tally(audit) -> tuple[int, int, int, int]:
    """``(claims, hold everywhere, fail somewhere, other)`` of one audit."""
    from symhop.verdict import Verdict

    keys = sorted({v.claim for v in audit.verdicts})
    hold = fail = 0
    for key in keys:
        found = {v.status for v in audit.verdicts if v.claim == key}
        if Verdict.FAILS in found:
            fail += 1
        elif found <= {Verdict.HOLDS, Verdict.VACUOUS}:
            hold += 1
    return len(keys), hold, fail, len(keys) - hold - fail


def build(out: Path, progress: Progress) -> Section:
    from certify.identities import LEGEND, counterexample_lines, format_markdown, run_audit
    from certify.recheck import recheck_failures
    from symhop.models.hopper_identities import identity_problem

    blocks = []
    files = []
    tallies, short = [], []
    for kinematics, psi in RUNS:
        progress(f"  identities: {kinematics} kinematics, psi={psi}")
        audit = run_audit(identity_problem(kinematics, psi))
        name = f"identities_{kinematics}_{psi}.json"
        write_text(out / name, json.dumps(audit.as_dict(), indent=1))
        files.append(name)
        n, hold, fail, other = _tally(audit)
        tallies.append(f"{kinematics}-angle, psi = {psi}: {fail} of {n} claims fail in some "
                       f"mode, {hold} hold in every mode, {other} neither"
                       .replace("exact-angle", "exact"))
        short.append(f"{fail}/{n} fail ({kinematics}, {psi})")
        check = recheck_failures(audit)
        rechecked = (f"All {check.checked} counterexamples re-evaluated in floats by CasADi "
                     "(`certify/recheck.py`): "
                     + ("every one lies in its mode and branch and violates the claim by "
                        "the reported residual." if check.passed else
                        f"**{len(check.problems)} did not reproduce**: "
                        + "; ".join(check.problems[:5])))
        blocks.append(f"### {kinematics} kinematics, psi = {psi}\n\n"
                      + rechecked + "\n\n"
                      + format_markdown(audit)
                      + "\n\nOne counterexample per claim (default parameters; all of them "
                      f"in [{name}]({name})):\n\n"
                      + "\n".join(f"- {line}" for line in counterexample_lines(audit)))
        if (kinematics, psi) == RUNS[0]:
            first = audit
    modes = sorted({(v.label, v.mode) for v in first.verdicts})
    claims = "\n".join(
        f"- `{c.key}` (eq {c.equation}): *{c.printed}*. Reading: {c.reading}."
        + (f" Assumption: {c.assumption}." if c.assumption else "")
        + f" Small-angle verdicts: {_where(first, c.key)}."
        for c in first.claims)
    text = (
        "Each printed identity of the paper is a claim `A == B` or `A <= 0` decided in each "
        "of the 16 contact modes and each branch of `psi` of the literal `paper` law "
        "(`symhop identities`, `certify/identities/`). The CasADi expressions (flows, "
        "energies, CasADi derivatives along the mode's flow) are translated exactly into "
        "sympy (`certify/symbolic.py`: the SX instruction list replayed, float constants as "
        "the exact binary fractions they are), with the parameters as symbols: `holds` means "
        "the numerator of `A - B` is the zero polynomial, for every parameter value. Exact "
        "kinematics: `sin`/`cos` become variables reduced modulo `s^2 + c^2 - 1`, which is "
        "also exact. A `fails` comes with a state inside the mode's domain (legs in contact "
        "compressed under the law, the others not) and the branch (`psi = +1`: "
        "`V >= V_LC*`), at the default parameters, where the residual is verified exactly "
        "in rational arithmetic for small angles (with `sin`/`cos`, exact kinematics, the "
        "check is 50-digit mpmath with a 1e-30 margin, not interval-safe), and re-evaluated "
        "in floats by CasADi below. "
        "`<= 0` is proved by a sign certificate (factors: positive parameters, even powers, "
        "even-monomial polynomials of one sign, the branch's defining polynomial). "
        f"Legend: {LEGEND}. Columns: mode label; one letter per branch (`psi=+1`, "
        "`psi=-1`).\n\nModes: " + ", ".join(f"{lab} = `{m}`" for lab, m in modes) + ".\n\n"
        + "\n\n".join(blocks)
        + "\n\nThe claims, the reading chosen where the print is garbled, and where each "
        "holds:\n\n" + claims + "\n\n"
        "`eq35-V1` and `eq35-rest` test the paper's conclusion `theta -> 0`: `V1` does not "
        "depend on the angles (so `V1 -> 0` constrains only the rates), and `eq35-rest` "
        "asks whether every tilted state at rest is a transverse equilibrium. "
        "`symhop identities --psi sat` gives the saturation branches (12 per mode: the "
        "energy error saturated at +1, -1 or linear, each transverse energy saturated or "
        "linear), the third audit above; its thin linear regions leave some cells undecided "
        "by the counterexample search.\n"
    )
    summary = ("Each printed identity (eqs 12-35, the leg table) decided exactly in each of "
               "the 16 contact modes and each psi branch of the literal law; every "
               "counterexample is an exact point of the mode's domain, re-checked by "
               "CasADi. " + "; ".join(tallies) + ".")
    findings = (Finding("The printed identities (eqs 12-35) hold in every contact mode",
                        "no: " + ", ".join(short) + " in some mode", "identities.md"),)
    return Section("Symbolic audit of the paper's identities", text, files, summary, findings)
