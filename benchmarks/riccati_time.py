"""Median wall time of the Riccati design over a population, for side-by-side runs.

The design of every draw (refusals included, as in the campaign) is timed on a second pass
over the draws (the first warms the caches). Compare two commits by running one process
per core at the same time:

    PYTHONPATH=<tree A> OPENBLAS_NUM_THREADS=1 python benchmarks/riccati_time.py 500 1 &
    PYTHONPATH=<tree B> OPENBLAS_NUM_THREADS=1 python benchmarks/riccati_time.py 500 1
"""

from __future__ import annotations

import statistics
import sys
import time
import warnings

import lmi_gimc as lg
from lmi_gimc.population import draw_population


def main(argv) -> int:
    n = int(argv[0]) if argv else 500
    seed = int(argv[1]) if len(argv) > 1 else 1
    warnings.simplefilter("ignore")
    draws = draw_population(n, seed)
    times: list[float] = []
    for _ in range(2):
        times = []
        for p in draws:
            t0 = time.perf_counter()
            try:
                lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
            except lg.LmiGimcError:
                pass
            times.append(time.perf_counter() - t0)
    print(f"{lg.__file__}: {n} draws of seed {seed}, median "
          f"{1e3 * statistics.median(times):.2f} ms, mean {1e3 * statistics.mean(times):.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
