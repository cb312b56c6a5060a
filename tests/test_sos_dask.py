"""Claims decided on Dask (certify/sos/decide/dispatch.py) get the local verdicts, records
and cache.

Run in a fresh interpreter: a Dask client leaves threads behind in its process, and
later tests of this process would then no longer fork their --jobs workers
(certify/sos/decide/workers.py).  The cluster is one process of threads, to stay fast.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = """
import json, sys
from fractions import Fraction as F
from distributed import Client, LocalCluster
from certify.sos.cache.store import ClaimCache
from certify.sos.claims.conditions import Condition
from certify.sos.poly.polynomial import Poly
from certify.sos.decide.run import decide_conditions
from certify.sos.hybrid.system import PolyMode, PolySystem

x, y = Poly.variables(2)
system = PolySystem("osc", ("x", "y"), (PolyMode("m", (y, -x - y)),))
v = {"V": {"m": x * x * F(3, 2) + x * y + y * y}}
conds = [Condition("decrease", "V", "m", rate=r, on_domain=False)
         for r in (F(55, 100), F(56, 100), F(1, 10))]
serial = decide_conditions(system, conds, v).results
cache = ClaimCache.open(sys.argv[1])
with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                  dashboard_address=None) as cluster, Client(cluster) as client:
    cold = decide_conditions(system, conds, v, scheduler=client, cache=cache).results
    warm = decide_conditions(system, conds, v, scheduler=client, cache=cache).results
print(json.dumps({
    "serial": [dict(r.record) for r in serial], "cold": [dict(r.record) for r in cold],
    "warm": [dict(r.record) for r in warm], "same_objects": all(
        r.condition is c for r, c in zip(cold, conds)),
    "cache": [[r.cache for r in cold], [r.cache for r in warm]]}))
"""


def _env() -> dict[str, str]:
    return {**os.environ, "OPENBLAS_NUM_THREADS": "1"}


def test_claims_on_a_dask_cluster_match_the_local_run_and_use_the_cache(tmp_path):
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path / "cache")],
                         capture_output=True, text=True, cwd=ROOT, env=_env(), check=True)
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert [r["status"] for r in got["serial"]] == ["certified", "refuted", "certified"]
    assert got["cold"] == got["serial"] and got["warm"] == got["serial"]
    assert got["same_objects"]  # the caller's conditions, not the workers' copies
    assert got["cache"] == [["miss"] * 3, ["hit"] * 3]


def test_a_bad_scheduler_address_is_one_line_and_exit_2():
    exe = Path(sys.executable).with_name("symhop")
    out = subprocess.run([str(exe), "certify", "--controller", "paper", "--mode",
                          "flight|energy+", "--no-cache", "--scheduler", "nonsense"],
                         capture_output=True, text=True, cwd=ROOT, env=_env())
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and "--scheduler 'nonsense'" in out.stderr
    assert "'local'" in out.stderr
