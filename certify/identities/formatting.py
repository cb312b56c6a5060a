"""The audit as text and markdown: the claim x mode table, counts, counterexamples."""

from __future__ import annotations

from symhop.verdict import Verdict

from .decision import Audit

CODES: dict[Verdict, str] = {Verdict.HOLDS: "H", Verdict.FAILS: "F", Verdict.HOLDS_IF: "C",
                            Verdict.UNDECIDED: "?", Verdict.OUTSIDE: "-", Verdict.VACUOUS: "."}
LEGEND = ("H holds exactly (for every positive parameter value), F fails (exactly verified "
          "counterexample), C holds under the claim's printed assumption, ? undecided, "
          "- outside what is decided exactly, . vacuous (no state of the claim is in the "
          "branch)")


def _columns(audit: Audit) -> list[tuple[int, str, list[str]]]:
    """(label, mode, branch names) in label order."""
    seen: dict[str, tuple[int, list[str]]] = {}
    for v in audit.verdicts:
        label, names = seen.setdefault(v.mode, (v.label, []))
        if v.branch not in names:
            names.append(v.branch)
    return sorted((label, mode, names) for mode, (label, names) in seen.items())


def summary_counts(audit: Audit) -> dict[str, dict[str, int]]:
    """Per claim of ``audit``: how many (mode, branch) cells have each status."""
    out: dict[str, dict[str, int]] = {c.key: {s.value: 0 for s in Verdict} for c in audit.claims}
    for v in audit.verdicts:
        out[v.claim][v.status.value] += 1
    return out


def _heading(audit: Audit) -> str:
    """``<title>: <option>=<value>, ..., <subject>``."""
    p = audit.problem
    return f"{p.title}: " + ", ".join([f"{k}={v}" for k, v in p.options]
                                      + ([p.subject] if p.subject else []))


def format_text(audit: Audit) -> str:
    """The claim x mode table of ``audit`` as plain text (one letter per psi branch)."""
    cols = _columns(audit)
    table = audit.table()
    branch_names = cols[0][2] if cols else []
    width = max(2, len(branch_names))
    lines = [
        _heading(audit),
        "Parameters symbolic; counterexamples at the default parameters.",
        LEGEND + ".",
        f"Columns: {audit.problem.columns}; one letter per branch "
        f"({', '.join(branch_names)}).",
        "",
        f"{'claim':14s} {'eq':9s} " + " ".join(f"{lab:<{width}d}" for lab, _, _ in cols)
        + "  H/F/C/?/.",
    ]
    counts = summary_counts(audit)
    for c in audit.claims:
        cells = []
        for _, mode, names in cols:
            cells.append("".join(CODES[table[(c.key, mode, b)].status] for b in names)
                         .ljust(width))
        n = counts[c.key]
        lines.append(f"{c.key:14s} {c.equation:9s} " + " ".join(cells)
                     + f"  {n['holds']}/{n['fails']}/{n['holds-if']}/{n['undecided']}"
                     f"/{n['vacuous']}")
    lines += ["", "Modes: " + ", ".join(f"{lab}={mode}" for lab, mode, _ in cols), "",
              "Claims (printed form; reading chosen):"]
    for c in audit.claims:
        extra = f" [assumption: {c.assumption}]" if c.assumption else ""
        lines.append(f"  {c.key}: {c.printed}  ({c.reading}){extra}")
    lines += ["", "One counterexample per failing claim (all of them: --json):"]
    lines += [f"  {line}" for line in counterexample_lines(audit)]
    return "\n".join(lines)


def counterexample_lines(audit: Audit) -> list[str]:
    """One counterexample per claim of ``audit`` (the lowest mode label that has one)."""
    lines = []
    for c in audit.claims:
        v = min((v for v in audit.verdicts if v.claim == c.key and v.counterexample),
                key=lambda v: v.label, default=None)
        if v is None or v.counterexample is None:
            continue
        state = ", ".join(f"{k}={val:g}" for k, val in v.counterexample.items())
        res = "" if v.residual is None else f"; residual {v.residual:.6g}"
        lines.append(f"{c.key} in {v.mode} ({v.branch}), {v.status.value}: {state}{res}")
    return lines


def format_markdown(audit: Audit) -> str:
    """The claim x mode table of ``audit`` as a markdown table."""
    cols = _columns(audit)
    table = audit.table()
    counts = summary_counts(audit)
    head = "| claim | eq | " + " | ".join(str(lab) for lab, _, _ in cols) + " | H/F/C/?/. |"
    rule = "|---|---|" + "---|" * len(cols) + "---|"
    rows = [head, rule]
    for c in audit.claims:
        cells = ["".join(CODES[table[(c.key, m, b)].status] for b in names)
                 for _, m, names in cols]
        n = counts[c.key]
        rows.append(f"| `{c.key}` | {c.equation} | " + " | ".join(cells)
                    + f" | {n['holds']}/{n['fails']}/{n['holds-if']}/{n['undecided']}"
                    f"/{n['vacuous']} |")
    return "\n".join(rows)
