"""The report sections that run on any model (``symhop report --only S --model M``).

A section module offers a model other than the hopper by defining ``build_model(out,
progress, spec) -> Section`` (:func:`symhop.report.build_report` calls it): ``orbit``,
``certificates`` and ``codegen`` take theirs from here.  Each writes its files under
names that carry the model's name (``orbit-<model>.json``...), so a model's page sits
next to the hopper's in the same report and replaces nothing of it.  The other
sections are about the paper's hopper and say so (:data:`symhop.report.HOPPER_ONLY`).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..io import write_text
from . import Finding, Progress, Section

if TYPE_CHECKING:
    from ..models.spec import ModelSpec


def _state(names: tuple[str, ...], x: np.ndarray) -> str:
    return ", ".join(f"{n} = {v:.10g}" for n, v in zip(names, x))


def _ref(spec: ModelSpec) -> str:
    """The ``--model`` reference that rebuilds ``spec`` (a zoo name, or its builder)."""
    from ..models.registry import REGISTRY

    target = spec.source.target if spec.source is not None else spec.name
    return spec.name if REGISTRY.get(spec.name) == target else target


def _label(spec: ModelSpec) -> str:
    """The model as a page names it: ``name``, and its description when it has one."""
    about = spec.description or spec.system.name
    return f"`{spec.name}`" + (f" ({about})" if about != spec.name else "")


def _params(spec: ModelSpec) -> str:
    """Every parameter value of the model this page is about (defaults included)."""
    return _state(spec.system.param_names, spec.system.params)


def orbit_section(out: Path, progress: Progress, spec: ModelSpec) -> Section:
    """``symhop orbit --model M`` as a page: the fixed point of the return map, its
    multipliers, the finite-difference and accuracy checks, the exact Lyapunov LMI of
    the computed Jacobian, the events of one period; everything also as strict JSON."""
    from certify.orbit.cycle import finite_or_null
    from certify.orbit.model import analyse_model, cycle_events

    progress(f"  orbit of {spec.name}: Newton, FD and accuracy checks, Lyapunov LMI")
    g = analyse_model(spec)
    fp, names = g.full, spec.system.state_names
    page = f"orbit-{spec.name}"
    data = g.as_dict()
    events = cycle_events(spec, fp)
    data.update(finite_or_null({"cycle_events": events}, "", data["unmeasured"]))
    write_text(out / f"{page}.json", json.dumps(data, indent=1, allow_nan=False) + "\n")
    assert spec.section is not None  # analyse_model checked it
    s = spec.section
    lines = [f"Model {_label(spec)}, controller "
             f"`{spec.controller}`, parameters {_params(spec)}; section "
             f"`{s.state} = {s.value:g}` ({s.direction}).", "",
             f"- verdict: **{fp.stability}** ({fp.message})"]
    if fp.converged:
        moduli = ", ".join(fp.modulus_text(abs(z), ".10g") for z in fp.multipliers)
        mults = ", ".join(f"{z.real:+.10g}{z.imag:+.10g}i" if fp.resolved(abs(z)) else
                          f"|lambda| {fp.modulus_text(abs(z))}" for z in fp.multipliers)
        lines += [f"- fixed point: {_state(names, fp.x)}",
                  f"- period {fp.period:.12g} s; modes {' -> '.join(fp.modes)}",
                  f"- nontrivial multipliers (chart {', '.join(fp.chart_names)}): {mults}; "
                  f"moduli {moduli}; spectral radius "
                  f"{fp.modulus_text(fp.spectral_radius, '.10g')} ({fp.multiplier_source}; "
                  f"error bound {fp.resolution:.1e})",
                  f"- finite-difference check of the exact Jacobian: max relative error "
                  f"{g.fd_error:.1e}; accuracy check (rtol / 100): max |dA| = "
                  f"{g.step_error:.1e}, max |d lambda| = {g.multiplier_step_error:.1e}",
                  f"- Lyapunov LMI P - A^T P A > 0: {g.certificate_word()}"]
        lines += [f"- event at t = {e['time']:.10g} s ({', '.join(e['guards'])}); after: "
                  + ", ".join(f"{k} = {v:.10g}" for k, v in (e["state_after"] or {}).items())
                  for e in events]
    lines += ["", f"All of it as JSON: [{page}.json]({page}.json) (the output of "
              f"`symhop orbit --model {_ref(spec)} --json`)."]
    finding = Finding(f"{spec.name}: a periodic orbit on its section", fp.stability,
                      f"{page}.md")
    return Section(f"Orbit of model {spec.name}", "\n".join(lines), [f"{page}.json"],
                   f"`{spec.name}`: {fp.stability}" + (
                       f", spectral radius {fp.spectral_radius:.6g}" if fp.converged else ""),
                   (finding,))


def certificates_check(spec: ModelSpec) -> None:
    """The one-line error of a model the energy claims cannot be read for (before any
    section is built): not polynomial, or a mode without an energy."""
    from certify.sos.models.claims import claims_polysystem as model_polysystem

    model_polysystem(spec)


def certificates_section(out: Path, progress: Progress, spec: ModelSpec) -> Section:
    """``symhop certify --model M`` then ``symhop verify``: the energy claims of a
    polynomial model (:mod:`certify.sos.zoo`), proven or refuted exactly, the written
    certificate re-checked against the model rebuilt from its origin."""
    from certify.sos.files.certificate import write_certificate
    from certify.sos.files.verify import verify_file
    from certify.sos.models.claims import certify_claims as certify_model

    progress(f"  energy claims of {spec.name} (SOS, exact rounding)")
    res = certify_model(spec)  # a model that is not polynomial is a one-line error
    name = f"certificates-{spec.name}.json"
    write_certificate(res.run.certificate(), out / name)
    # the user named this model on the command line, so its origin may be their code
    ver = verify_file(out / name, trust_model=True)
    counts = ", ".join(f"{k} {v}" for k, v in res.run.counts().items())
    rows = ["| claim | status | reason |", "|---|---|---|"]
    rows += [f"| `{r.condition.id}` | {r.status} | {r.reason.replace('|', '/')} |"
             for r in res.run.results]
    word = "verified" if ver.ok else "NOT verified: " + "; ".join(
        [*ver.errors, *(f"{c.id}: {c.reason}" for c in ver.checks if not c.ok)])
    text = (f"Model `{spec.name}` ({_params(spec)}): the mode energies' claims "
            "(`E >= 0` on the domain, `dE/dt <= 0` in each mode, `E(R(x)) <= E(x)` at each "
            f"guard), {counts} in {res.seconds:.1f} s. The certificate [{name}]({name}), "
            f"rebuilt from its origin and re-checked exactly by `symhop verify`: {word}."
            "\n\n" + "\n".join(rows))
    findings = tuple(Finding(f"{spec.name}: {r.condition.id}", r.status,
                             f"certificates-{spec.name}.md") for r in res.run.results)
    return Section(f"Certificates of model {spec.name}", text, [name],
                   f"`{spec.name}`: {counts}; {word}", findings)


def codegen_section(out: Path, progress: Progress, spec: ModelSpec) -> Section:
    """``symhop codegen --model M && make``: the C export compiled with ``-Werror`` and
    its closed loop (the example program) against ``symhop simulate`` on the default
    start, final state and event times."""
    from ..codegen.crosscheck import make
    from ..codegen.model import export_model
    from ..simulate import simulate

    if shutil.which("cc") is None or shutil.which("make") is None:
        return Section(f"C export of model {spec.name}", "Not run: no C compiler or make "
                       "on this machine.", [], f"`{spec.name}`: not run (no C compiler)")
    t_end = float(spec.t_end)
    with tempfile.TemporaryDirectory() as tmp:
        progress(f"  export {spec.name} and build it (-Werror)")
        res = export_model(spec, Path(tmp, "c"), command=f"symhop codegen --model {_ref(spec)}")
        make(res.out)  # the Makefile's -std=c99 -Wall -Wextra -Werror
        ran = subprocess.run([str(res.out / res.example), "--t-end", repr(t_end), "--events"],
                             capture_output=True, text=True, check=True).stdout
    final = dict(re.findall(r" (\w+)=(\S+)", ran.split("final state")[1].splitlines()[0]))
    c_events = [float(t) for t in re.findall(r"^event t=(\S+)", ran, re.M)]
    traj = simulate(spec.system, spec.initial_state(), t_end, step=spec.step)
    names = spec.system.state_names
    d_state = float(np.max(np.abs([float(final[n]) for n in names] - traj.final_state)))
    py_events = [e.time for e in traj.events]
    d_events = (float(np.max(np.abs(np.subtract(c_events, py_events)))) if c_events
                and len(c_events) == len(py_events) else (0.0 if c_events == py_events
                                                          else float("inf")))
    same = len(c_events) == len(py_events)
    text = (f"Model `{spec.name}` ({_params(spec)}) exported to C99 (`symhop codegen "
            f"--model {_ref(spec)}`), "
            "built with `-std=c99 -Wall -Wextra -Werror`, and its example program run for "
            f"{t_end:g} s from the default start: {len(c_events)} events in C, "
            f"{len(py_events)} in Python; largest difference of the final state "
            f"{d_state:.1e}, of the event times "
            + (f"{d_events:.1e}." if same else "(not comparable: the event counts differ)."))
    ok = same and max(d_state, d_events) <= 1e-10
    verdict = (f"holds (difference {max(d_state, d_events):.1e})" if ok else
               "not reproduced (" + (f"difference {max(d_state, d_events):.1e}" if same
                                     else "event counts differ") + ")")
    return Section(f"C export of model {spec.name}", text, [],
                   f"`{spec.name}`: C closed loop vs Python, {verdict}",
                   (Finding(f"{spec.name}: the C export runs Python's closed loop", verdict,
                            f"codegen-{spec.name}.md"),))


__all__ = ["certificates_check", "certificates_section", "codegen_section", "orbit_section"]
