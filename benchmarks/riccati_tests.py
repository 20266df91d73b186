"""Riccati γ tests per design on the first regular draws of a population seed.

``info["iterations"]`` counts the tests of the γ search and of the bracket's
certification (the upper start and its doublings included; the probe and the design
level are one test each on top). Deterministic: a change of the search shows here
without timing noise.

    python benchmarks/riccati_tests.py [N=160] [SEED=1]
"""

from __future__ import annotations

import statistics
import sys
import warnings

import lmi_gimc as lg
from lmi_gimc.population import draw_population


def main(argv) -> int:
    n = int(argv[0]) if argv else 160
    seed = int(argv[1]) if len(argv) > 1 else 1
    warnings.simplefilter("ignore")
    counts = {}
    for p in draw_population(n, seed):
        if not p.regular:
            continue
        try:
            d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
        except lg.LmiGimcError:
            continue
        counts[p.seed] = d.info["iterations"]
    v = sorted(counts.values())
    worst = max(counts, key=counts.get)
    print(f"{len(v)} regular draws of the first {n} of seed {seed}: tests per design "
          f"(search + certification) mean {statistics.mean(v):.2f}, median "
          f"{statistics.median(v):g}, 90 % {v[int(0.9 * (len(v) - 1))]}, worst {v[-1]} "
          f"({worst})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
