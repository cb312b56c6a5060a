"""A region proof is about exactly the closed loop the user gave (certify.region.binding):
the functions come from the model object itself, the certificate carries their digest,
verify rebuilds the origin and compares; unstable fixed points are refused; what a file
may ask verify to compute is bounded; workers do not outlive verify."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("flint")

from region_helpers import symhop_region  # noqa: E402

from symhop.cli import main  # noqa: E402

#: the hopper with the ``symhop`` law's roll-rate term scaled to 0.3 (unstable:
#: multiplier about -1.53 where the default law's gait has spectral radius 3e-3)
WEAK_ROLL = '''
from dataclasses import dataclass, replace

from symhop.hopper import HopperParams, build_hopper
from symhop.hopper.model import SIGNS
from symhop.hopper.ours import SymhopController
from symhop.models import hopper


@dataclass(frozen=True)
class WeakRoll(SymhopController):
    scale: float = 0.3

    def commands(self, model, contact):
        out = super().commands(model, contact)
        back = (1 - self.scale) * model.par("Kd_phi") * model.s("phidot")
        return {leg: v + SIGNS[leg][1] * back for leg, v in out.items()}


def build():
    spec = hopper.build(controller="symhop")
    hop = build_hopper(HopperParams(), WeakRoll(), "small")
    return replace(spec, system=hop.system, hopper=hop)
'''


@pytest.fixture(scope="module")
def weak_roll(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("models") / "weak_roll.py"
    path.write_text(WEAK_ROLL)
    return path


def test_the_unstable_roll_rate_variant_is_not_certified(weak_roll, tmp_path, capsys):
    cert = tmp_path / "r.json"
    code = main(["orbit", "--model", f"{weak_roll}:build", "--no-fd", "--certify-region",
                 "--workers", "1", "--region-samples", "50", "--certificate", str(cert)])
    out = capsys.readouterr().out
    assert code == 1
    assert "region of attraction: NOT CERTIFIED: the float analysis says the fixed point " \
           "is unstable (spectral radius 1.529)" in out
    assert "CERTIFIED:" not in out.replace("NOT CERTIFIED:", "")
    assert not cert.exists()  # refused before any proof work: nothing written


def test_a_law_with_changed_gains_never_inherits_the_default_laws_proof(weak_roll):
    """Same registered name, other gains: another loop, another digest, and the proof's
    tapes evaluate the user's law (the default law's tapes were used before)."""
    from certify.region.contact_map import ContactRegion, contact_tapes
    from symhop.models import load_model

    default = symhop_region()
    spec = load_model(f"{weak_roll}:build")
    assert spec.controller == default.as_dict()["origin"]["controller"] == "symhop"
    weak = ContactRegion.of(spec)
    assert weak.digest != default.digest
    assert weak.as_dict()["origin"]["target"] == f"{weak_roll}:build"
    four = frozenset({"l1", "l2", "r1", "r2"})
    x = np.array([3.2, 0.0, 0.0, -1.0, 0.0, 0.5])  # compressed, rolling at 0.5 rad/s
    p = spec.system.params
    for region, system in ((weak, spec.system), (default, load_model(
            "hopper", {"controller": "symhop"}).system)):
        tapes, _ = contact_tapes(region)
        import casadi as ca

        law = ca.Function("u", [tapes.x, tapes.p], [tapes.law(four)])
        mode = next(m for m in system.modes if m.contact == four)
        assert np.allclose(np.asarray(law(x, p)), np.asarray(mode.feedback(x, p)),
                           rtol=0, atol=1e-15)
    assert not np.allclose(
        np.asarray(next(m for m in spec.system.modes if m.contact == four).feedback(x, p)),
        np.asarray(next(m for m in load_model("hopper", {"controller": "symhop"}).system.modes
                        if m.contact == four).feedback(x, p)))


def _hopper_doc(origin: dict, digest: str) -> dict:
    """A region certificate's frame around a hopper problem (verify checks the binding
    before it reads any enclosure)."""
    from certify.region.certificate import FORMAT

    problem = symhop_region().as_dict()
    problem.update(origin=origin, digest=digest)
    return {"format": FORMAT, "problem": problem, "coordinates": [], "region": [],
            "norm_T": [], "boxes": [], "drops": None, "chains": [], "drops_converge": False,
            "certified": True, "contraction_bound": 0.0, "reason": "", "seconds": 0.0,
            "chain_seconds": 0.0}


def test_a_certificate_of_the_default_law_presented_as_the_variants_is_rejected(weak_roll):
    from certify.region import verify_region

    default = symhop_region().as_dict()
    swapped = dict(default["origin"], target=f"{weak_roll}:build", options={})
    ok, why = verify_region(_hopper_doc(swapped, default["digest"]), progress=False)
    assert not ok and "--trust-model" in why  # a file's code is not imported unasked
    ok, why = verify_region(_hopper_doc(swapped, default["digest"]), progress=False,
                            trust_model=True)
    assert not ok and why.startswith("not bound to its model: its digest") and \
        "the proof is of another system" in why
    # the default origin with another loop's digest: rejected the same way
    ok, why = verify_region(_hopper_doc(default["origin"], "0" * 64), progress=False)
    assert not ok and "is not the digest" in why


VDP_OTHER = '''
import casadi as ca
from dataclasses import replace

from symhop.models import van_der_pol


def build():
    spec = van_der_pol.build()
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 0), ca.SX.sym("p", 1)
    f = ca.Function("vdp_f", [x, u, p], [ca.vertcat(x[1], p[0] * (1 - x[0] ** 2) * x[1]
                                                     - 1.01 * x[0])], ["x", "u", "p"], ["xdot"])
    mode = replace(spec.system.modes[0], flow=f)
    return replace(spec, system=replace(spec.system, modes=(mode,)))
'''


@pytest.fixture(scope="module")
def vdp_cert(tmp_path_factory) -> Path:
    cert = tmp_path_factory.mktemp("vdp") / "vdp.json"
    assert main(["orbit", "--model", "van_der_pol", "--no-fd", "--certify-region",
                 "--region-half", "2e-3", "--workers", "1", "--certificate", str(cert),
                 "--json"]) == 0
    return cert


def test_a_van_der_pol_proof_moved_to_another_flow_is_rejected(vdp_cert, tmp_path, capsys):
    """The same name (van_der_pol), another flow in a user's file: the digest differs;
    with the digest forged to the file's too, the recomputed enclosures (of the file's
    flow) are not inside the stored ones."""
    from certify.region import verify_region
    from certify.region.hybrid_map import hybrid_loop
    from symhop.models import load_model

    other = tmp_path / "vdp_other.py"
    other.write_text(VDP_OTHER)
    doc = json.loads(vdp_cert.read_text())
    origin = dict(doc["problem"]["origin"], target=f"{other}:build", options={})
    doc["problem"]["origin"] = origin
    ok, why = verify_region(doc, workers=1, progress=False, trust_model=True)
    assert not ok and "is not the digest" in why
    doc["problem"]["digest"] = hybrid_loop(load_model(f"{other}:build")).digest
    ok, why = verify_region(doc, workers=1, progress=False, trust_model=True)
    assert not ok and "does not contain the recomputed" in why, why


def _no_enclosures(monkeypatch) -> None:
    import certify.orbit.sweep as sweep

    def refuse(*args, **kwargs):
        raise AssertionError("verify started enclosure work")

    monkeypatch.setattr(sweep, "run_tasks", refuse)


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["problem"].__setitem__("order", 1000000), "problem.order must be an integer "
     "in [1, 40], got 1000000"),
    (lambda d: d["problem"].__setitem__("h0", float("inf")), "problem.h0 must be a number"),
    (lambda d: d["problem"].__setitem__("tol", -1.0), "problem.tol must be a number"),
    # a remainder target of 1e-300 shrinks every step to its floor: hours of work per box
    (lambda d: d["problem"].__setitem__("tol", 1e-300), "problem.tol must be a number"),
    (lambda d: d["boxes"].extend([d["boxes"][0]] * 5000), "at most 4096 boxes"),
    (lambda d: d["problem"]["origin"].__setitem__("target", "os:system"),
     "outside the model registry"),
    (lambda d: d["problem"].__setitem__("digest", "0" * 64), "is not the digest"),
])
def test_unbounded_or_unbound_files_are_rejected_before_any_enclosure(vdp_cert, monkeypatch,
                                                                       edit, message):
    from certify.region import verify_region

    doc = json.loads(vdp_cert.read_text())
    edit(doc)
    _no_enclosures(monkeypatch)
    ok, why = verify_region(doc, workers=1, progress=False)
    assert not ok and message in why, why


def _with_drops(doc: dict, **plan) -> dict:
    lo, hi = doc["region"][0]
    d = {"lower": [lo], "upper": [hi], "counts": [1], "max_links": 6,
         "min_side": 1 / 64, "shrink": 0.7}
    d.update(plan)
    doc.update(drops=d, chains=[{"box": [[lo, hi]], "links": [doc["boxes"][0]["image"]]}],
               drops_converge=True)
    return doc


@pytest.mark.parametrize("plan, message", [
    ({"shrink": -5}, "drops.shrink must be a number in (0, 1000]"),
    ({"shrink": "0.7"}, "drops.shrink must be a number"),
    ({"min_side": 0}, "drops.min_side must be a number in (0, 1]"),
    ({"max_links": 10**6}, "drops.max_links must be an integer in [1, 32]"),
    ({"counts": [10**5]}, "at most 65536 first tiles"),
    ({"extra": 1}, "drops must hold lower, upper"),
])
def test_forged_plan_fields_are_rejected_not_passed_as_text(vdp_cert, monkeypatch, plan,
                                                            message):
    from certify.region import verify_region

    doc = _with_drops(json.loads(vdp_cert.read_text()), **plan)
    _no_enclosures(monkeypatch)
    ok, why = verify_region(doc, workers=1, progress=False)
    assert not ok and message in why, why


def test_a_chain_longer_than_the_plan_says_is_rejected(vdp_cert, monkeypatch):
    from certify.region import verify_region

    doc = _with_drops(json.loads(vdp_cert.read_text()), max_links=1)
    doc["chains"][0]["links"] *= 2
    _no_enclosures(monkeypatch)
    ok, why = verify_region(doc, workers=1, progress=False)
    assert not ok and "the plan's max_links is 1" in why, why


def test_symhop_verify_of_order_1e6_exits_1_with_the_limit(vdp_cert, tmp_path, capsys):
    doc = json.loads(vdp_cert.read_text())
    doc["problem"]["order"] = 1000000
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    assert main(["verify", str(bad)]) == 1
    assert "problem.order must be an integer in [1, 40]" in capsys.readouterr().out


def test_an_old_region_format_is_named_not_misread(vdp_cert, tmp_path, capsys):
    doc = json.loads(vdp_cert.read_text())
    doc["format"] = "symhop.region/2"
    old = tmp_path / "old.json"
    old.write_text(json.dumps(doc))
    assert main(["verify", str(old)]) == 1
    assert "written in format 'symhop.region/2'" in capsys.readouterr().out


#: a parent running two region-style workers that sleep; it prints their pids
POOL = '''
import os, sys, time
from certify.orbit.sweep import run_tasks
from certify.region.workers import die_with_parent


def nap(k):
    die_with_parent()
    sys.stdout.write(f"{os.getpid()}\\n")  # one write: the two workers share the pipe
    sys.stdout.flush()
    time.sleep(60)


if __name__ == "__main__":
    from symhop.cli.region_verify import _signals_end_workers
    with _signals_end_workers():
        run_tasks(nap, [0, 1], workers=2, progress=False)
'''


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is dead: it only waits for its (dead) parent's reaping
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(sys.platform != "linux", reason="PR_SET_PDEATHSIG is Linux's")
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_workers_end_with_their_parent(tmp_path, sig):
    script = tmp_path / "pool.py"
    script.write_text(textwrap.dedent(POOL))
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    pids = [int(proc.stdout.readline()) for _ in range(2)]
    proc.send_signal(sig)
    proc.wait(timeout=30)
    deadline = time.monotonic() + 20
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(p) for p in pids), f"orphaned workers {pids} after {sig!r}"


def test_parameter_overrides_are_bound_and_read_back_exactly():
    """A parameter override is part of the loop (its double is digested) and of the
    origin; the file's problem rebuilds the same problem."""
    from certify.region.contact_map import ContactRegion
    from certify.region.schema import spec_from_dict
    from symhop.models import load_model

    spec = load_model("hopper", {"controller": "symhop"}, {"Kd_phi": 0.006})
    region = ContactRegion.of(spec)
    assert region.digest != symhop_region().digest
    d = region.as_dict()
    assert d["origin"]["overrides"] == {"Kd_phi": 0.006}
    assert spec_from_dict(d) == region
    d["origin"]["overrides"] = {"Kd_phi": 0.0060000000000000001}  # the same double
    assert spec_from_dict(d) == region
    d["origin"]["overrides"] = {"Kd_phi": 0.006000000000000001}  # the next double up
    with pytest.raises(ValueError, match="is not the digest"):
        spec_from_dict(d)


#: the ``symhop`` hopper plus a flight guard whose reset kicks thetadot by 5 rad/s once
#: theta rises through 5e-7 rad: silent on the level cycle, active on part of a core box
KICK = '''
from dataclasses import replace

import casadi as ca

from symhop.hybrid import Guard
from symhop.models import hopper


def build():
    spec = hopper.build(controller="symhop")
    system = spec.system
    flight = next(m for m in system.modes if not m.contact)
    x, p = ca.SX.sym("x", system.nx), ca.SX.sym("p", system.npar)
    g = ca.Function("kick_g", [x, p], [5e-7 - x[1]])
    r = ca.Function("kick_r", [x, p], [x + ca.DM([0, 0, 0, 0, 5.0, 0])])
    kick = Guard("kick", flight.name, flight.name, g, "kick", r)
    new = replace(system, guards=tuple(system.guards) + (kick,))
    return replace(spec, system=new, hopper=replace(spec.the_hopper, system=new))
'''


def test_a_guard_the_proof_does_not_follow_is_refused_not_left_out_of_the_digest(tmp_path):
    """Every guard of the system is bound: an extra guard with a reset (here silent on the
    cycle itself) is refused, where it used to leave the digest equal to the default's."""
    from certify.region.binding import BindingError
    from certify.region.contact_map import ContactRegion
    from symhop.models import load_model

    path = tmp_path / "kick.py"
    path.write_text(KICK)
    spec = load_model(f"{path}:build")
    with pytest.raises(BindingError, match="guards beyond its contacts.*kick"):
        ContactRegion.of(spec)
