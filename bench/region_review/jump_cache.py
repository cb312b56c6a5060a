"""cluster._JUMPS is keyed by id(SystemTapes); system_tapes is an lru_cache of 16, so an
evicted SystemTapes can be freed and a later one of another model can get its id: then
_jump returns the other model's f_after - f_before.  Prints whether that happened.

Usage: python bench/region_review/jump_cache.py
"""

import gc
import sys

from flint import arb

sys.path.insert(0, "bench/region_review")
from cascade_model import build  # noqa: E402

from certify.region import cluster  # noqa: E402
from certify.region.hybrid_map import hybrid_loop  # noqa: E402
from certify.region.system_tapes import system_tapes  # noqa: E402


def jump_of(twist: float) -> tuple[int, list]:
    tp = system_tapes(hybrid_loop(build(twist=twist)), "arb")
    x = [arb(0.3), arb(0.0), arb(0.0), arb(0.0)]
    out = cluster._jump(tp, "mK", "mKL")(x, tp.params)[0]
    return id(tp), [float(v.mid()) for v in out]


def main() -> None:
    seen: dict[int, float] = {}
    for i in range(60):
        twist = float(i)
        ident, jump = jump_of(twist)
        want = 1.5 + twist  # f_KL - f_K in w: gamma (1.5 by default) + twist
        if abs(jump[2] - want) > 1e-12:
            print(f"model twist={twist}: _jump gives {jump[2]}, true {want} "
                  f"(id reused from twist={seen.get(ident)})")
            print("RESULT: stale jump tape")
            return
        seen[ident] = twist
        gc.collect()
    print("RESULT: no id reuse observed in 60 models")


if __name__ == "__main__":
    main()
