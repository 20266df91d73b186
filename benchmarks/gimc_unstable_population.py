"""LMI and Youla GIMC designs on the seeded unstable plants of the test suite.

For each of the 24 plants of ``tests/test_gimc_unstable.py`` (its generator), the
closed-form Q-design plant with K0 as in that test, with both K0 factorisations, is
designed by ``lmi`` and ``youla`` and judged against the Riccati optimum of the same
plant: verified, internally stable as implemented, never below the optimum, and the gap
of the delivered exact norm. Run from the repository root:

    python benchmarks/gimc_unstable_population.py
"""

from __future__ import annotations

import importlib.util
import sys
import warnings
from pathlib import Path

import control as ct
import numpy as np

import lmi_gimc as lg

ROOT = Path(__file__).resolve().parents[1]


def _generator():
    sys.path.insert(0, str(ROOT / "tests"))
    spec = importlib.util.spec_from_file_location("t", ROOT / "tests" / "test_gimc_unstable.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _plant(T, k: int):
    rng = np.random.default_rng([k, 18])
    size = 1 if k % 3 else 2
    G, W1, W2 = T._unstable_plant(rng, size)
    if k % 3 == 1:
        fastest = max(np.abs(ct.poles(G)).max(), np.abs(ct.poles(W1)).max())
        G, W1, W2 = (ct.c2d(X, min(0.01, 0.2 / fastest), method="zoh") for X in (G, W1, W2))
    Pp = lg.mixed_sensitivity_plant(G, W1, W2, None)
    try:
        K0 = lg.h2syn(Pp, size, size).controller
    except lg.AssumptionError:
        K0 = lg.hinfsyn(Pp, size, size, method="riccati").controller
    return G, W1, W2, K0, size


def main() -> int:
    warnings.simplefilter("ignore")
    T = _generator()
    gaps: dict[str, list[float]] = {"lmi": [], "youla": []}
    bad = 0
    for k in range(24):
        G, W1, W2, K0, n = _plant(T, k)
        for coprime in (False, True):
            P = lg.gimc_plant(G, K0, W1, W2, None, form="closed", k0_coprime=coprime)
            ref = lg.hinfsyn(P, n, n, method="riccati").gamma_opt
            for m in gaps:
                d = lg.hinfsyn(P, n, n, method=m)
                loop = lg.GimcLoop(ct.ss(G), ct.ss(K0), lg.q_from_controller(d.controller),
                                   k0_coprime=coprime)
                ok = d.verified and loop.is_stable() and d.gamma >= ref * (1 - 1e-6)
                bad += not ok
                gaps[m].append(d.gamma / ref - 1)
                print(f"{k:2d} coprime={coprime!s:5} {m:5} ok={ok} gap {gaps[m][-1]:.2e}",
                      flush=True)
    for m, g in gaps.items():
        print(f"{m}: worst gap {max(g):.3g}, within 1 %: {sum(x <= 1e-2 for x in g)} of {len(g)}")
    print(f"not verified, unstable or below the optimum: {bad}")
    return int(bad > 0)


if __name__ == "__main__":
    sys.exit(main())
