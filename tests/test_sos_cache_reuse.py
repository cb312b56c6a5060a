"""What the claim cache may reuse (certify/sos/cache/reuse.py) and what it reads and keeps
(certify/sos/cache/store.py): a failed solve is not kept, a kill ends the run, an edited
undecided or vacuous entry cannot hide a refutation, odd files are misses."""

from __future__ import annotations

import hashlib
import json
import os
import threading
from fractions import Fraction as F

import pytest
from test_sos_cache import CONDS, STATUSES, V, entries, run, system

from certify.sos.cache import store as cache_mod
from certify.sos.cache.store import ClaimCache
from certify.sos.claims.conditions import Condition
from certify.sos.decide.run import decide_conditions
from certify.sos.poly.polynomial import Poly
from symhop.cli import main


def _failing_solvers(monkeypatch, exc_type=MemoryError):
    """Every Clarabel and SCS solve raises ``exc_type`` (memory pressure, a kill...)."""
    import clarabel
    import scs

    class Broken:
        def __init__(self, *a, **k):
            pass

        def solve(self):
            raise exc_type("simulated")

    monkeypatch.setattr(clarabel, "DefaultSolver", Broken)
    monkeypatch.setattr(scs, "SCS", Broken)


def test_a_failed_solve_is_not_cached_and_the_next_run_decides(tmp_path, monkeypatch):
    cache = ClaimCache.open(tmp_path)
    with monkeypatch.context() as m:
        _failing_solvers(m)
        failed = run(cache)
    # the refutation needs no solve; the true claims are undecided, for this run only
    assert [r.status for r in failed] == ["undecided"] * 3 + ["refuted", "undecided"]
    assert all("MemoryError" in r.transient for r in failed if r.status == "undecided")
    assert len(entries(cache)) == 1
    again = run(cache)
    assert [r.status for r in again] == STATUSES
    assert [r.cache for r in again] == ["miss", "miss", "miss", "hit", "miss"]


def test_a_kill_during_a_solve_ends_the_run(tmp_path, monkeypatch):
    class Stop(BaseException):  # as symhop.cli's SIGTERM, or Ctrl-C
        pass

    _failing_solvers(monkeypatch, Stop)
    with pytest.raises(Stop):
        run(ClaimCache.open(tmp_path))
    panic = type("PanicException", (BaseException,), {"__module__": "pyo3_runtime"})
    _failing_solvers(monkeypatch, panic)  # a Rust panic is a solver failure, not a stop
    assert "PanicException" in run(None)[0].transient


def test_sigterm_in_a_solve_exits_143_and_writes_nothing(tmp_path, capsys, monkeypatch):
    from symhop.cli import _Terminated

    _failing_solvers(monkeypatch, _Terminated)
    out = tmp_path / "cert.json"
    argv = ["certify", "--controller", "paper", "--mode", "l1|energy+", "--jobs", "1",
            "--cache-dir", str(tmp_path / "c"), "--out", str(out)]
    assert main(argv) == 143
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "terminated" in err, err
    assert not out.exists()
    # claims decided before the kill are kept (complete verdicts); none is undecided
    kept = [json.loads(p.read_text()) for p in (tmp_path / "c").rglob("*.json")]
    assert all(e["status"] in ("refuted", "certified") for e in kept), kept


def _forge(cache, cond, status, **record):
    path = next(p for p in entries(cache)
                if json.loads(p.read_text())["record"]["condition"] == cond.to_json())
    entry = json.loads(path.read_text())
    rec = {k: v for k, v in entry["record"].items() if k not in ("counterexample", "proof")}
    entry.update(status=status, solver_status=record.pop("solver_status", "not attempted"),
                 record={**rec, "status": status, **record})
    path.write_text(json.dumps(entry))


def test_an_undecided_or_vacuous_entry_cannot_hide_a_refutation(tmp_path):
    cache = ClaimCache.open(tmp_path)
    run(cache)
    _forge(cache, CONDS[3], "undecided", reason="forged: looks fine")
    res = run(cache)
    assert res[3].status == "refuted"
    assert "hides a refutation: the counterexample search finds the point" in res[3].cache
    _forge(cache, CONDS[3], "vacuous", reason="forged")
    res = run(cache)
    assert res[3].status == "refuted" and "vacuous record has no proof" in res[3].cache
    proof = dict(res[2].record)["proof"]  # the true claim's proof under the false one
    _forge(cache, CONDS[3], "vacuous", reason="forged", proof=proof)
    res = run(cache)
    assert res[3].status == "refuted" and "vacuous record failed the exact re" in res[3].cache
    # a true claim's proof relabelled vacuous: its set has a point, so certified
    path, entry = next((p, json.loads(p.read_text())) for p in entries(cache)
                       if json.loads(p.read_text())["record"]["condition"]
                       == CONDS[2].to_json())
    entry["status"] = entry["record"]["status"] = "vacuous"
    entry["record"]["reason"] = "vacuous: forged"
    path.write_text(json.dumps(entry))
    res = run(cache)
    assert res[2].status == "certified" and "certified, not vacuous" in res[2].cache
    assert [r.cache for r in run(cache)] == ["hit"] * len(CONDS)
    # an undecided entry that records a failed solve was never stored: forged or stale
    _forge(cache, CONDS[2], "undecided", reason="x", solver_status="solver_error")
    assert "did not end cleanly" in run(cache)[2].cache


def test_a_vacuous_verdict_is_derived_again_when_reused(tmp_path):
    x, _ = Poly.variables(2)
    conds = [Condition("positivity", "V", "b", eps=F(0), on_domain=False)]
    functions = {"V": {**V["V"], "b": Poly.const(2, F(3))}}
    cache = ClaimCache.open(tmp_path)
    cold = decide_conditions(system(), conds, functions, cache=cache).results
    assert cold[0].status == "vacuous" and "is constant" in cold[0].reason
    warm = decide_conditions(system(), conds, functions, cache=cache).results
    assert (warm[0].status, warm[0].cache, warm[0].record) == ("vacuous", "hit",
                                                               cold[0].record)
    [path] = entries(cache)
    entry = json.loads(path.read_text())
    entry["record"]["reason"] = "vacuous: nothing to see"
    path.write_text(json.dumps(entry))
    again = decide_conditions(system(), conds, functions, cache=cache).results
    assert "reason is not what the data shows" in again[0].cache
    assert again[0].record == cold[0].record


def test_the_false_ball_s_jump_claim_edited_to_vacuous_is_refuted(tmp_path, capsys):
    model = tmp_path / "ball15.py"
    model.write_text(
        "import dataclasses\nimport numpy as np\n"
        "from symhop.models import bouncing_ball as bb\n"
        "from symhop.models.spec import Parameter\n\n"
        "def build(controller='none'):\n"
        "    spec = bb.build(controller)\n"
        "    s = dataclasses.replace(spec.system, params=np.array([1.5, 9.81]))\n"
        "    e = Parameter('e', 1.5, '1', 0.0, 2.0, 'restitution (super-elastic)')\n"
        "    return dataclasses.replace(spec, system=s, parameters=(e, bb.PARAMETERS[1]))\n")
    argv = ["certify", "--model", f"{model}:build", "--cache-dir", str(tmp_path / "c"),
            "--jobs", "1", "--json"]
    assert main(argv) == 0
    [jump] = [r for r in json.loads(capsys.readouterr().out)["results"]
              if r["condition"] == "jump"]
    assert jump["status"] == "refuted"
    path = next(p for p in (tmp_path / "c").rglob("*.json")
                if json.loads(p.read_text())["id"] == jump["id"])
    entry = json.loads(path.read_text())
    entry["status"] = entry["record"]["status"] = "vacuous"
    entry["record"].pop("counterexample")
    entry["record"]["reason"] = "forged"
    path.write_text(json.dumps(entry))
    assert main(argv[:-1]) == 0
    out = capsys.readouterr().out
    assert f"{jump['id']}: refuted" in out and "vacuous (cached)" not in out
    assert "its vacuous record has no proof" in out
    assert "1 solved (1 of them had an entry that was rejected)" in out


def _load_in_time(cache, key):
    got = []
    t = threading.Thread(target=lambda: got.append(cache.load(key)), daemon=True)
    t.start()
    t.join(10)
    assert not t.is_alive(), "reading the entry blocked"
    return got[0]


def test_a_fifo_a_link_or_a_huge_file_is_a_miss_with_a_note(tmp_path, monkeypatch):
    cache = ClaimCache.open(tmp_path)
    keys = ["a" * 64, "b" * 64, "c" * 64, "d" * 64]
    for k in keys:
        cache.path(k).parent.mkdir(parents=True, exist_ok=True)
    os.mkfifo(cache.path(keys[0]))
    os.symlink("/dev/zero", cache.path(keys[1]))
    cache.path(keys[2]).write_text(json.dumps({"format": cache_mod.FORMAT, "key": keys[2]}))
    os.symlink(cache.path(keys[2]), cache.path(keys[3]))
    monkeypatch.setattr(cache_mod, "MAX_ENTRY_BYTES", 10)
    assert "a FIFO (named pipe), not a file" in _load_in_time(cache, keys[0])
    assert "symbolic link" in _load_in_time(cache, keys[1])
    assert "larger than" in _load_in_time(cache, keys[2])
    assert "symbolic link" in _load_in_time(cache, keys[3])
    assert len(cache.notes) == 4 and cache.load("e" * 64) == "absent"


def test_each_verdict_is_stored_as_soon_as_it_is_decided(tmp_path, monkeypatch):
    from certify.sos.decide import dispatch

    class Stop(BaseException):
        pass

    calls, real = [], dispatch.run_single

    def third_interrupts(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise Stop
        return real(*args, **kwargs)

    monkeypatch.setattr(dispatch, "run_single", third_interrupts)
    cache = ClaimCache.open(tmp_path)
    with pytest.raises(Stop):
        run(cache)
    assert len(entries(cache)) == 2


def test_the_code_version_covers_every_source_file_of_the_checker():
    from certify.sos.files.certificate import source_digest, source_files

    root = cache_mod.Path(cache_mod.__file__).parents[1]  # certify/sos
    files = source_files()
    assert {p.relative_to(root).as_posix() for p in files} == {
        p.relative_to(root).as_posix() for p in root.rglob("*.py")}
    assert any(p.parent.name == "kinds" for p in files)
    h = hashlib.sha256()
    for p in files:
        h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes())
    assert source_digest() == h.hexdigest()[:16]
