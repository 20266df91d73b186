"""Time of ``hinf_norm`` on the closed loops the Riccati method verifies on a population.

Designs the first N draws of a seed with ``method="riccati"``, keeps each delivered
closed loop, and times ``hinf_norm`` on all of them (three passes after a warm-up),
with the mean number of Hamiltonian (QZ) tests per norm. Compare two commits by running
one process per core at the same time:

    PYTHONPATH=<tree A> OPENBLAS_NUM_THREADS=1 python benchmarks/norm_time.py 200 1 &
    PYTHONPATH=<tree B> OPENBLAS_NUM_THREADS=1 python benchmarks/norm_time.py 200 1
"""

from __future__ import annotations

import sys
import time
import warnings

import lmi_gimc as lg
import lmi_gimc.norms as norms
from lmi_gimc.population import draw_population


def _loops(n: int, seed: int) -> list:
    loops = []
    for p in draw_population(n, seed):
        try:
            d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
        except lg.LmiGimcError:
            continue
        loops.append(lg.lft(p.plant, d.controller, p.nmeas, p.ncon))
    return loops


def main(argv) -> int:
    n = int(argv[0]) if argv else 200
    seed = int(argv[1]) if len(argv) > 1 else 1
    warnings.simplefilter("ignore")
    loops = _loops(n, seed)
    qz = [0]
    inner = norms._imaginary_eigs

    def counted(*args):
        qz[0] += 1
        return inner(*args)

    norms._imaginary_eigs = counted
    for CL in loops:
        lg.hinf_norm(CL)
    qz[0] = 0
    t0 = time.perf_counter()
    for _ in range(3):
        for CL in loops:
            lg.hinf_norm(CL)
    per = (time.perf_counter() - t0) / (3 * len(loops))
    print(f"{lg.__file__}: {len(loops)} loops of the first {n} draws of seed {seed}: "
          f"{1e3 * per:.3f} ms per norm, {qz[0] / (3 * len(loops)):.2f} QZ per norm")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
