"""The LMI method on the structured interior point (``interface="ipm"``) against the
Riccati method, on population draws of a chosen size range.

    OPENBLAS_NUM_THREADS=1 python benchmarks/ipm_population.py SEED COUNT MIN_STATES MAX_STATES

Draws ``lmi_gimc.population.draw_population(COUNT, SEED)`` with MIN–MAX states; per draw
the ipm design's γ_opt ± stated accuracy, the Riccati γ_opt, their relative difference,
the time and three verdicts: *wrong* (γ_opt − accuracy above the exact norm of a
verified controller of either method), *covered* (|γ_LMI − γ_Ric| within the sum of
their stated accuracies; singular draws, where Riccati refuses, count as covered) and
*verified*. The last line sums them up.
"""

from __future__ import annotations

import math
import sys
import time
import warnings

import lmi_gimc as lg
from lmi_gimc.population import draw_population


def _riccati(p) -> tuple[float, float, float]:
    try:
        r = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    except lg.LmiGimcError:
        return math.nan, math.nan, math.nan
    return r.gamma_opt, r.gamma_opt_accuracy, r.gamma


def _row(p, stats: dict[str, int]) -> str:
    t0 = time.perf_counter()
    try:
        d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi", interface="ipm")
    except lg.LmiGimcError as err:
        stats["failed"] += 1
        return f"{p.name}: failed: {type(err).__name__}: {str(err)[:100]}"
    t = time.perf_counter() - t0
    ric, racc, rexact = _riccati(p)
    best = min(x for x in (d.gamma, rexact) if not math.isnan(x))
    wrong = d.gamma_opt - d.gamma_opt_accuracy > best * (1 + 1e-9)
    covered = math.isnan(ric) or abs(d.gamma_opt - ric) <= d.gamma_opt_accuracy + racc
    rel = abs(d.gamma_opt - ric) / abs(ric) if ric and not math.isnan(ric) else math.nan
    stats["wrong"] += wrong
    stats["not covered"] += not covered
    stats["above 1e-5"] += rel > 1e-5
    stats["not verified"] += not d.verified
    return (f"{p.name} n={p.plant.nstates} ipm={d.gamma_opt:.7g}±{d.gamma_opt_accuracy:.1e} "
            f"riccati={ric:.7g} rel={rel:.1e} {t:.1f}s wrong={wrong} covered={covered} "
            f"verified={d.verified}")


def main(argv) -> int:
    seed, count, lo, hi = (int(a) for a in argv)
    warnings.simplefilter("ignore")
    pop = [p for p in draw_population(count, seed) if lo <= p.plant.nstates <= hi]
    stats = dict.fromkeys(("failed", "wrong", "not covered", "above 1e-5", "not verified"), 0)
    for p in pop:
        print(_row(p, stats), flush=True)
    print(f"{len(pop)} draws: " + ", ".join(f"{k} {v}" for k, v in stats.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
