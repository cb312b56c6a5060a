"""Compare a region certificate of bench/region_review/bag_model.py with the engine.

Usage: python bench/region_review/bag_check.py CERT.json BUILDER

At a start inside the certified box S where the engine fires l and j in one bag at k's
crossing (the wedge ``y0 < w0 < y0 + K q0^2``, module docstring of the model), the
engine's return map is C^1 nearby; its Jacobian by central differences (in the
certificate's coordinates z, ``y = y* + L z``) is printed with the certified DP
enclosure, and every entry outside it is flagged.  A second start just outside the
wedge (l and j on their own guards) for contrast.
"""

import json
import sys

import numpy as np

from symhop.models import load_model
from symhop.simulate import simulate


def _hex(pairs):
    return np.array([[float.fromhex(a), float.fromhex(b)] for a, b in pairs])


def main(cert_path: str, builder: str) -> int:
    cert = json.load(open(cert_path))
    prob = cert["problem"]
    model = load_model(f"bench/region_review/bag_model.py:{builder}")
    par = dict(zip(model.system.param_names, model.system.params))
    ystar = np.array([float.fromhex(v) for v in prob["centre"]])
    L = np.array([[float.fromhex(v) for v in r] for r in prob["basis"]])
    box = cert["boxes"][0]
    lo_hi = np.array([[[float.fromhex(a), float.fromhex(b)] for a, b in r] for r in box["dp"]])
    image = _hex(box["image"])
    S = _hex(box["box"])
    rho, K, al, ga = par["rho"], par["K"], par["alpha"], par["gamma"]

    def ret(zc):
        y = ystar + L @ zc
        traj = simulate(model.system, np.concatenate([[0.5], y]), t_end=1.0 + 1e-9)
        return np.linalg.solve(L, traj.final_state[1:] - ystar)

    q = 0.9 * min(S[:, 1]) / max(abs(np.linalg.inv(L)[:, 4]).max(), 1.0)
    q0 = rho * (ystar[4] + q)
    bad = 0
    for name, frac in (("bag (in the wedge)", 0.5), ("no cascade", -0.5)):
        # the chart start: y = y*, q near the box's edge, w0 - y0 = frac K q0^2
        y0 = rho * (ystar[0] - al / 4)
        w0_star = rho * (ystar[1] - ga / 4)
        chart = ystar.copy()
        chart[4] = ystar[4] + q
        chart[1] = ystar[1] + (y0 + frac * K * q0**2 - w0_star) / rho
        z = np.linalg.solve(L, chart - ystar)
        assert np.all((S[:, 0] <= z) & (z <= S[:, 1])), z
        eps = 1e-11
        dp = np.column_stack([(ret(z + eps * e) - ret(z - eps * e)) / (2 * eps)
                              for e in np.eye(5)])
        img = ret(z)
        print(f"{name}: start z = {z}")
        print("  engine DP (z coordinates):\n", np.array2string(dp, precision=4))
        print(f"  image {img}, inside the certified image: "
              f"{bool(np.all((image[:, 0] <= img) & (img <= image[:, 1])))}")
        for i in range(5):
            for j in range(5):
                lo, hi = lo_hi[i, j]
                out = not (lo - 1e-5 <= dp[i, j] <= hi + 1e-5)  # FD noise ~4e-6
                if out:
                    bad += 1
                    print(f"  DP[{i},{j}]: engine {dp[i, j]:+.6f}, certified "
                          f"[{lo:+.6f}, {hi:+.6f}]  OUTSIDE")
    print("certified DP (z coordinates), lower and upper:")
    print(np.array2string(lo_hi[:, :, 0], precision=4))
    print(np.array2string(lo_hi[:, :, 1], precision=4))
    print("entries outside the certified DP:", bad)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
