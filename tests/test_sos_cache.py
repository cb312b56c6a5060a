"""The claim cache (certify/sos/cache/store.py): hits are re-checked, edits miss, bad files are
misses, and `symhop certify` reports what the cache did."""

from __future__ import annotations

import json
from fractions import Fraction as F

import pytest

from certify.sos.cache.store import ClaimCache
from certify.sos.claims.conditions import Condition
from certify.sos.decide.run import decide_conditions
from certify.sos.hybrid.system import PolyMode, PolySystem
from certify.sos.poly.polynomial import Poly
from symhop.cli import main

X, Y = Poly.variables(2)
V = {"V": {"a": X * X * F(3, 2) + X * Y + Y * Y, "b": X * X + Y * Y}}
# decrease rates: certified, refuted (the best rate of V in mode a is ~0.55), certified
CONDS = ([Condition("positivity", "V", m, eps=F(1, 100), on_domain=False) for m in "ab"]
         + [Condition("decrease", "V", "a", rate=r, on_domain=False)
            for r in (F(1, 10), F(56, 100))]
         + [Condition("decrease", "V", "b", rate=F(1), on_domain=False)])
STATUSES = ["certified", "certified", "certified", "refuted", "certified"]


def system(damping: F = F(1)) -> PolySystem:
    return PolySystem("osc", ("x", "y"), (PolyMode("a", (Y, -X - Y.scale(damping))),
                                          PolyMode("b", (-X, -Y))))


def run(cache, sys_=None):
    return decide_conditions(sys_ or system(), CONDS, V, cache=cache).results


def entries(cache):
    return sorted(cache.directory.rglob("*.json"))


def test_a_warm_run_reuses_every_verdict_after_its_exact_recheck(tmp_path):
    cache = ClaimCache.open(tmp_path / "c")
    cold = run(cache)
    assert [r.status for r in cold] == STATUSES and {r.cache for r in cold} == {"miss"}
    assert len(entries(cache)) == len(CONDS)
    warm = run(cache)
    assert [r.cache for r in warm] == ["hit"] * len(CONDS)
    assert [dict(r.record) for r in warm] == [dict(r.record) for r in cold]
    assert run(None)[0].cache == ""  # no cache: nothing said


def _entry(cache, cond):
    path = next(p for p in entries(cache)
                if json.loads(p.read_text())["record"]["condition"] == cond.to_json())
    return path, json.loads(path.read_text())


def test_a_tampered_entry_is_not_believed_but_solved_again(tmp_path):
    cache = ClaimCache.open(tmp_path)
    run(cache)
    # the refuted claim forged "certified" with the true claim's proof
    forged_path, forged = _entry(cache, CONDS[3])
    _, true_one = _entry(cache, CONDS[2])
    record = json.loads(json.dumps(true_one["record"]))
    record.update(id=CONDS[3].id, condition=CONDS[3].to_json(), claim=CONDS[3].claim())
    forged.update(status="certified", record=record)
    # a certified proof with one Gram entry changed: the identity fails
    path, entry = _entry(cache, CONDS[2])
    entry["record"]["proof"]["sos"]["gram"][0][0] = "7"
    path.write_text(json.dumps(entry))
    forged_path.write_text(json.dumps(forged))
    res = run(cache)
    assert [r.status for r in res] == STATUSES  # neither edit changed a verdict
    assert res[2].cache.startswith("rejected: its certified record failed the exact re-check")
    assert "identity fails" in res[2].cache and res[2].cache.endswith("solved again")
    assert res[3].cache.startswith("rejected: its certified record failed the exact re-check")
    assert [r.cache for r in run(cache)] == ["hit"] * len(CONDS)  # rewritten by the re-solve


def test_an_edited_mode_misses_only_its_own_claims(tmp_path):
    cache = ClaimCache.open(tmp_path)
    run(cache)
    res = run(cache, system(damping=F(2)))  # mode a's flow changes, mode b's does not
    # positivity reads V and the sets, not the flow: it is unchanged in mode a too
    assert [r.cache for r in res] == ["hit", "hit", "miss", "miss", "hit"]
    other_v = {"V": {**V["V"], "b": X * X + Y * Y.scale(2)}}
    res = decide_conditions(system(), CONDS, other_v, cache=cache).results
    assert [r.cache for r in res] == ["hit", "miss", "hit", "hit", "miss"]


def test_a_corrupt_or_foreign_file_is_a_miss_with_a_note(tmp_path):
    cache = ClaimCache.open(tmp_path)
    run(cache)
    files = entries(cache)
    files[0].write_text("{not json")
    files[1].write_bytes(b"\xff\xfe")
    files[2].write_text(json.dumps({"format": "something else"}))
    data = json.loads(files[3].read_text())
    files[3].write_text(json.dumps({**data, "key": "0" * 64}))
    data = json.loads(files[4].read_text())
    data["record"]["condition"]["rate"] = 5  # breaks the schema (a number, not "p/q")
    files[4].write_text(json.dumps(data))
    fresh = ClaimCache.open(tmp_path)
    res = run(fresh)
    assert [r.status for r in res] == STATUSES
    assert all(r.cache.startswith("rejected") for r in res), [r.cache for r in res]
    assert len(fresh.notes) == 4 and any("not JSON" in n for n in fresh.notes)
    assert any("breaks the certificate schema" in r.cache for r in res)


def test_the_cli_reports_the_cache_and_no_cache_stores_nothing(tmp_path, capsys,
                                                             monkeypatch):
    default = tmp_path / "default"
    monkeypatch.setenv("SYMHOP_SOS_CACHE", str(default))
    argv = ["certify", "--controller", "paper", "--mode", "l1|energy+", "--jobs", "1"]
    assert main(argv + ["--no-cache"]) == 0
    assert "cache" not in capsys.readouterr().out and not default.exists()
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "0 claims re-checked exactly, 0 undecided re-searched, 8 solved" in out
    files = sorted(default.rglob("*.json"))
    assert len(files) == 8
    files[0].write_text("garbage")
    assert main(argv + ["--cache-dir", str(default)]) == 0
    out = capsys.readouterr().out
    import re  # which claim's file was spoilt depends on the key: 7 reused either way

    counts = re.search(r"(\d) claims re-checked exactly, (\d) undecided re-searched, 1 solved "
                       r"\(1 of them", out)
    assert counts and int(counts[1]) + int(counts[2]) == 7, out
    assert "ignored: not JSON" in out and "Traceback" not in out
    assert main(argv + ["--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert {r["cache"] for r in summary["results"]} == {"hit", "hit: re-searched"}
    assert summary["cache"]["reused"] == 8 and summary["cache"]["notes"] == []
    assert (summary["cache"]["rechecked"], summary["cache"]["researched"]) == (6, 2)


@pytest.mark.parametrize("extra,match", [
    (["--no-cache", "--cache-dir", "x"], "--cache-dir and --no-cache contradict"),
    (["--cache-dir", "{file}"], "--cache-dir: cache folder .* cannot create it"),
    (["--cache-dir", ""], "--cache-dir: an empty folder name"),
])
def test_bad_cache_options_exit_2_with_one_line(tmp_path, capsys, extra, match):
    import re

    afile = tmp_path / "afile"
    afile.write_text("")
    extra = [e.replace("{file}", str(afile / "sub")) for e in extra]
    code = main(["certify", "--controller", "paper", "--mode", "flight|energy+", *extra])
    err = capsys.readouterr().err
    assert code == 2 and re.search(match, err) and len(err.strip().splitlines()) == 1, err


def test_an_unusable_default_folder_only_loses_the_cache(tmp_path, capsys, monkeypatch):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    monkeypatch.setenv("SYMHOP_SOS_CACHE", str(blocker / "sos"))
    assert main(["certify", "--controller", "paper", "--mode", "flight|energy+",
                 "--jobs", "1"]) == 0
    out, err = capsys.readouterr()
    assert "no claim cache this run" in err and "--cache-dir DIR" in err
    assert "certified 5" in out and "claims reused" not in out
