"""A sketch of a fix for the bag defect (bench/region_review/bag_model.py), applied at run
time to certify.region.saltation (nothing in certify/ is edited): where label ``lab`` may
cascade in ``cube[later]``, the engine fires it in one bag with any further labels whose
guards are below zero there, so its flow difference is taken from every ``cube[M]`` with
``later <= M`` and ``lab`` not in ``M`` (it fires after, or together with, ``M - later``),
not from ``cube[later]`` alone.  Prints the certified ``dz'/dy`` with and without it.

Usage: python bench/region_review/bag_fix_sketch.py
"""

import numpy as np

import certify.region.saltation as salt
from certify.region.hybrid_map import HybridRegion, enclose_hybrid_box
from certify.region.intervals import ball_of
from symhop.models import load_model

ORIGINAL = salt.window_saltations


def window_saltations_bags(cube, fired, labels, guard, jump, box, par, memo):
    from flint import arb_mat

    n = len(box)
    possible = {f: m for f, m in cube.items() if fired <= f}
    mats = {label: [] for label in labels}
    for f, before in possible.items():
        for k in (k for k in labels if k not in f):
            sec = guard(before, k)
            on = salt.on_level(sec, box, par)
            row = arb_mat(1, n, sec.grad(on, par)[0]) / sec.lie(on, par)[0][0]
            df = jump(before, cube[f | {k}])(on, par)[0]
            mats[k].append(arb_mat(n, 1, df) * row)
            for later, mode in possible.items():
                if not f | {k} <= later:
                    continue
                for lab in (lab for lab in labels if lab not in later):
                    col = salt._cascade_jump(guard, jump, memo, before, mode,
                                             cube[later | {lab}], lab, on, par)
                    if col is None:
                        continue
                    # the bag: lab after (or with) any labels of M - later
                    for m_set, m_mode in possible.items():
                        if later <= m_set and lab not in m_set:
                            # on k's surface (a superset of where lab cascades)
                            d = jump(m_mode, cube[m_set | {lab}])(on, par)[0]
                            mats[lab].append(arb_mat(n, 1, list(d)) * row)
    return [salt.hull_mat(mats[label]) for label in labels]


def main() -> None:
    model = load_model("bench/region_review/bag_model.py:build_twin")
    centre = (0.005, 0.0, 0.0075, 0.05, 0.0)
    for name, fn in (("as is", ORIGINAL), ("with bags", window_saltations_bags)):
        salt.window_saltations = fn
        import certify.region.cluster as cl
        cl.window_saltations = fn
        dp = enclose_hybrid_box(HybridRegion.of(model, centre, np.eye(5)),
                                [ball_of(-1e-6, 1e-6)] * 5).dp
        print(f"{name}: certified dz'/dy = {dp[3, 0]} (the engine in the wedge: -0.1)")


if __name__ == "__main__":
    main()
