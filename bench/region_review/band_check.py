"""Starts of the band model's certified box whose l would fire ``dt`` after k, for a few
``dt`` around the engine's band: which end in the trap.

Usage: python bench/region_review/band_check.py CERT.json
"""

import json
import sys

import numpy as np

from symhop.models import load_model
from symhop.simulate import simulate


def main(cert_path: str) -> int:
    cert = json.load(open(cert_path))
    prob = cert["problem"]
    ystar = np.array([float.fromhex(v) for v in prob["centre"]])
    L = np.array([[float.fromhex(v) for v in r] for r in prob["basis"]])
    box = np.array([[float.fromhex(a), float.fromhex(b)] for a, b in cert["boxes"][0]["box"]])
    model = load_model("bench/region_review/band_model.py:build")
    par = dict(zip(model.system.param_names, model.system.params))
    rho, al, ga = par["rho"], par["alpha"], par["gamma"]
    trapped = 0
    for dt in (0.0, 5e-11, 1e-10 + 5e-14, 1e-10 + 9e-14, 2e-10, 1e-9):
        y = ystar[0]
        y0 = rho * (y - al / 4)  # y (and s) at the wrap's end: k fires at s = 0.25 + y0
        w = ga / 4 + (y0 + dt) / rho  # w0 = y0 + dt: l fires dt after k
        chart = np.array([y, w, ystar[2]])
        z = np.linalg.solve(L, chart - ystar)
        inside = bool(np.all((box[:, 0] <= z) & (z <= box[:, 1])))
        traj = simulate(model.system, np.array([0.5, y, w, 0.0]), t_end=1.0 + 1e-9)
        names = {model.system.modes[m].name for m in np.unique(traj.mode)}
        trap = "mTrap" in names
        trapped += trap and inside
        print(f"dt = {dt:.4e}: in S {inside}, engine ends in the trap: {trap}")
    print("certified:", cert["certified"], "| starts of S the engine traps:", trapped)
    return 1 if trapped and cert["certified"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
