"""A drop-set proof in shards (certify.region.shards): each shard verifies, the merge
checks exactly that they tile the set, an interrupted run resumes, tampering is caught.

Known answer: Van der Pol (mu = 1) attracts every start ``(x, 0)`` near its cycle's
crossing ``x*``; the set ``D = [x* + 0.05, x* + 0.058]`` in 4 tiles is chained into the
core ``S = x* +- 4e-3`` (test_region_chain.py proves one such tile).
"""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from cli_run import run  # noqa: E402

from certify.region import VanDerPol, verify_region  # noqa: E402
from certify.region.chain import ChainPlan, split_tile  # noqa: E402
from certify.region.problems import vdp_crossing_guess  # noqa: E402
from certify.region.shards import (  # noqa: E402
    Progress,
    Shard,
    load_shards,
    merge_shards,
    parse_shard,
    prove_shards,
    proven_radius,
    shard_covers,
    shard_tiles,
)

ROOT = Path(__file__).resolve().parents[1]
X = vdp_crossing_guess(1.0)
CORE = ([X - 4e-3], [X + 4e-3])
PLAN = ChainPlan((X + 0.05,), (X + 0.058,), (4,), max_links=4)


def _prove(path: Path, indices=(0, 1), count=2, plan=PLAN):
    return prove_shards(VanDerPol(), *CORE, [1], np.eye(1), plan, list(indices), count,
                        str(path), workers=1, progress=False)


@pytest.fixture(scope="module")
def shards(tmp_path_factory):
    path = tmp_path_factory.mktemp("shards") / "vdp.json"
    core, records = _prove(path)
    assert core is not None and core.certified, core
    return path, records


def test_shards_own_interleaved_grid_tiles_and_parse():
    plan = ChainPlan((0.0, 1.0), (4.0, 1.0), (4, 1))
    assert [t[0] for t in shard_tiles(plan, Shard(1, 3))] == [(1.0, 2.0)]
    assert [t[0] for t in shard_tiles(plan, Shard(0, 3))] == [(0.0, 1.0), (3.0, 4.0)]
    assert parse_shard("all/3", 4) == ([0, 1, 2], 3)
    assert parse_shard("2/3", 4) == ([2], 3)
    for bad in ("3/3", "-1/2", "x/2", "1", "all/0"):
        with pytest.raises(ValueError, match="I/N or all/N"):
            parse_shard(bad, 4)
    with pytest.raises(ValueError, match="at most 4"):
        parse_shard("0/5", 4)


def test_a_shard_is_covered_by_its_split_tiles_and_nothing_else():
    plan = ChainPlan((3.5, 0.0, 0.0), (3.5, 1.0, 1.0), (1, 2, 2))
    s = Shard(1, 2)  # grid tiles 1 and 3: phi in [0.5, 1], theta in either half
    mine = shard_tiles(plan, s)
    split = [{"box": b, "links": []} for b in split_tile(mine[0]) + [mine[1]]]
    assert shard_covers(split, plan, s) is None
    assert "grid tile" in shard_covers(split[1:], plan, s)  # a gap
    other = [{"box": b, "links": []} for b in shard_tiles(plan, Shard(0, 2))]
    assert "does not own" in shard_covers(split + other[:1], plan, s)
    wide = [{"box": [(3.5, 3.5), (0.0, 1.0), (0.5, 1.0)], "links": []}]
    assert "not inside one grid tile" in shard_covers(wide, plan, s)


def test_the_proven_radius_is_the_distance_to_the_nearest_unproven_tile():
    plan = ChainPlan((-1.0, 0.0), (1.0, 0.0), (4, 1))
    chains = [{"box": [(a, a + 0.5), (0.0, 0.0)], "links": []} for a in (-1.0, -0.5, 0.0, 0.5)]
    assert proven_radius(chains, plan) == 1
    chains[3]["error"] = "not inside S after 4 returns"
    assert proven_radius(chains, plan) == Fraction(1, 2)
    chains[1]["error"] = "x"
    assert proven_radius(chains, plan) == 0


def test_shards_verify_and_merge_into_the_whole_set(shards, capsys):
    path, records = shards
    assert [(r["shard"], r["tiles"], r["proven"], r["skipped"]) for r in records] == [
        ("0/2", 2, 2, False), ("1/2", 2, 2, False)]
    code, out, _ = run(capsys, "verify", "--json", "--merge", *[r["path"] for r in records])
    got = json.loads(out)
    assert code == 0 and got["ok"] and got["whole"], got
    assert (got["tiles"], got["proven"]) == (4, 4), got
    assert got["radius"] == pytest.approx(4e-3, rel=1e-12) and got["radius"] <= 0.004 + 1e-15
    assert "2 shards tile the set D" in got["reason"] and "proven whole" in got["reason"]
    code, out, _ = run(capsys, "verify", "--merge", records[0]["path"])
    assert code == 1 and "rejected: shards [1] of 2 are missing" in out, out


def _edited(records, k, edit):
    docs = copy.deepcopy(load_shards([r["path"] for r in records]))
    edit(docs[k][1])
    return docs


@pytest.mark.parametrize("edit, why", [
    (lambda d: d.__setitem__("shard", {"index": 0, "count": 2}), "is also"),
    (lambda d: d.__setitem__("shard", {"index": 1, "count": 3}), "is of 2"),
    (lambda d: d.pop("shard"), "not a shard certificate"),
    (lambda d: d["problem"].__setitem__("digest", "0" * 64), "'problem' differs"),
    (lambda d: d["region"][0].__setitem__(1, (X + 5e-3).hex()), "'region' differs"),
    (lambda d: d["drops"].__setitem__("upper", [(X + 0.06).hex()]), "'drops' differs"),
])
def test_the_merge_rejects_shards_of_another_set_core_model_or_count(shards, edit, why):
    res = merge_shards(_edited(shards[1], 1, edit), workers=1, progress=False)
    assert not res.ok and why in res.reason, res.reason


@pytest.mark.parametrize("edit, why", [
    (lambda d: d["chains"].pop(), "do not tile shard 1/2"),
    (lambda d: d.__setitem__("shard", {"index": 0, "count": 2}), "does not own"),
    (lambda d: d.__setitem__("shard", {"index": 2, "count": 2}), "0 <= index < count"),
    (lambda d: d.__setitem__("drops_converge", False), "drops_converge"),
])
def test_a_tampered_shard_is_rejected(shards, edit, why):
    doc = _edited(shards[1], 1, edit)[1][1]
    ok, reason = verify_region(doc, workers=1, progress=False)
    assert not ok and why in reason, reason


def test_an_interrupted_run_resumes_from_the_shards_written(shards, tmp_path):
    path, records = shards
    before = {r["path"]: Path(r["path"]).read_bytes() for r in records}
    core, again = _prove(path)
    assert core is None and all(r["skipped"] for r in again)  # not even the core is run
    assert {p: Path(p).read_bytes() for p in before} == before
    # a shard of another plan at the same path is not taken for done
    other = ChainPlan(PLAN.lower, PLAN.upper, (4,), max_links=3)
    target = tmp_path / "vdp.json"
    for p, data in before.items():
        (tmp_path / Path(p).name).write_bytes(data)
    core, redo = _prove(target, indices=(1,), plan=other)
    assert core is not None and [r["skipped"] for r in redo] == [False]


def test_progress_states_the_time_left_from_the_cost_per_tile():
    lines: list[str] = []
    bar = Progress(6, True, lines.append)
    bar.start -= 10.0  # 10 s spent on the first shard's 2 tiles
    bar.reporter(Shard(0, 3), 2)(0, 2, 1, 1, 2)
    assert "1 of 1 final tiles proven, 2 split tiles next, 4 first tiles in later shards" \
           in lines[0]
    assert "5.0 s per tile, about 0m30s left" in lines[0], lines  # (2 + 4) x 5 s


DASK = """
import json, sys
import numpy as np
from distributed import LocalCluster
from certify.region import VanDerPol
from certify.region.chain import ChainPlan
from certify.region.problems import vdp_crossing_guess
from certify.region.shards import prove_shards

x = vdp_crossing_guess(1.0)
plan = ChainPlan((x + 0.01,), (x + 0.014,), (2,), max_links=4)
out = sys.argv[1]
args = (VanDerPol(), [x - 4e-3], [x + 4e-3], [1], np.eye(1), plan, [1], 2)
prove_shards(*args, out + "/local.json", workers=2, progress=False)
with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                  dashboard_address=None) as cluster:
    prove_shards(*args, out + "/dask.json", scheduler=cluster.scheduler_address,
                 progress=False)
"""

TIMINGS = ("seconds", "chain_seconds")


def test_a_shard_on_a_dask_cluster_is_the_local_shard_byte_for_byte(tmp_path):
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    subprocess.run([sys.executable, "-c", DASK, str(tmp_path)], cwd=ROOT, env=env,
                   check=True, capture_output=True, timeout=600)
    local, dask = ((tmp_path / f"{w}.shard-1-of-2.json").read_text() for w in ("local", "dask"))

    def strip(text: str) -> str:
        doc = json.loads(text)
        assert all(isinstance(doc.pop(k), float) for k in TIMINGS)
        return json.dumps(doc, indent=1)

    assert json.loads(local)["chains"] and json.loads(local)["drops_converge"]
    assert strip(local) == strip(dask)
    # only the timing lines differ in the files as written
    diff = [(a, b) for a, b in zip(local.splitlines(), dask.splitlines()) if a != b]
    assert all(a.split(":")[0].strip(' "') in TIMINGS for a, _ in diff), diff


def test_shard_options_are_checked_before_any_computation(capsys):
    code, _, err = run(capsys, "orbit", "--model", "van_der_pol", "--certify-region",
                       "--region-shard", "0/2")
    assert code == 2 and "--region-shard needs --region-drops" in err, err
    code, _, err = run(capsys, "orbit", "--certify-region", "--region-drops", "1e-4",
                       "--region-shard", "2/2")
    assert code == 2 and "--region-shard must be I/N or all/N" in err, err
    code, _, err = run(capsys, "verify")
    assert code == 2 and "CERT.json or --merge" in err, err


@pytest.mark.parametrize("shard", [[], ["--region-drops", "1e-4", "--region-shard", "all/1"]])
def test_the_open_loop_hopper_is_never_certified(tmp_path, capsys, shard):
    """``--controller none``: the float analysis finds the fixed point unstable (spectral
    radius about 80); the guard refuses before any proof work, shards or not."""
    cert = tmp_path / "none.json"
    code, out, _ = run(capsys, "orbit", "--controller", "none", "--certify-region",
                       "--workers", "1", "--region-samples", "0", "--certificate",
                       str(cert), *shard)
    assert code == 1
    assert "region of attraction: NOT CERTIFIED: the float analysis says the fixed point " \
           "is unstable" in out, out
    assert "CERTIFIED:" not in out.replace("NOT CERTIFIED:", "")
    assert not any(tmp_path.iterdir())  # nothing written, no shard file either
