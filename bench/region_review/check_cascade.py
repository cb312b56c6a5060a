"""Check a certificate of ``cascade_model.py`` against the float return map where the
engine cascades (a point that fires k first with its guard of l already negative in mK).

Usage: python bench/region_review/check_cascade.py CERT.json [alpha gamma rho K]
(the parameters of the certificate's run).  Prints, at points of the certified box inside
the cascade wedge, the finite-difference DP of the engine's return map, the closed form
of the model's docstring, and whether each entry lies in the stored DP enclosure.
"""

import json
import sys

import numpy as np

from certify.orbit.model import return_map

sys.path.insert(0, "bench/region_review")
from cascade_model import build  # noqa: E402


def main() -> None:
    cert = json.load(open(sys.argv[1]))
    alpha, gamma, rho, k = (float(v) for v in (sys.argv[2:6] or (0.02, 0.05, 0.9, 5e4)))
    spec = build(alpha=alpha, gamma=gamma, rho=rho, K=k)
    f = float.fromhex
    box = cert["boxes"][0]
    dp = np.array([[(f(a), f(b)) for a, b in row] for row in box["dp"]])
    image = [(f(a), f(b)) for a, b in box["image"]]
    lm = np.array([[f(v) for v in r] for r in cert["problem"]["basis"]])
    ys = np.array([f(v) for v in cert["problem"]["centre"]])
    r = f(box["box"][0][1])
    rm = return_map(spec)
    rm.coords(np.insert(ys, 0, 0.5))
    t = np.linalg.inv(lm)

    def pz(z):
        return t @ (rm.evaluate(ys + lm @ z, jacobian=False, guess=0.5).y1 - ys)

    bad = 0
    for dq in (0.9, 0.7, -0.8):
        dy = -0.5 * r
        # cascade: 0 < rho (dw - dy) < K (rho dq)^2; put dw a third of the way in
        eps = k * rho * (dq * r) ** 2 / 3
        z = np.array([dy, dy + eps, dq * r])  # basis is the identity here (checked)
        h = eps / 20
        fd = np.column_stack([(pz(z + h * e) - pz(z - h * e)) / (2 * h) for e in np.eye(3)])
        inside = (dp[:, :, 0] - 1e-6 <= fd) & (fd <= dp[:, :, 1] + 1e-6)
        img = pz(z)
        img_in = all(lo <= v <= hi for v, (lo, hi) in zip(img, image))
        print(f"z = {z}: FD DP of the engine's map\n{np.array2string(fd, precision=5)}")
        print(f"  closed form (cascade): dw'/dy = {-gamma * rho:.5g}, dw'/dw = {rho:.5g}")
        print(f"  stored DP rows w: {dp[1].tolist()}")
        print(f"  FD DP inside stored DP: {inside.all()} ({(~inside).sum()} entries out);"
              f" image inside: {img_in}")
        bad += int(not inside.all())
    print("RESULT:", "stored DP misses the engine's DP" if bad else "all inside")


if __name__ == "__main__":
    main()
