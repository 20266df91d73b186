"""What the LMI γ stage's second run buys: designs with both runs, and with the second run
replaced by an empty one, on the scaling plants of run.py.

    OPENBLAS_NUM_THREADS=1 python benchmarks/lmi_second_run.py two 16:1 20:20 24:2 &
    OPENBLAS_NUM_THREADS=1 python benchmarks/lmi_second_run.py one 16:1 20:20 24:2

(``n:seed``; run the two modes side by side, one per core.) Each line: the design time,
γ_opt's error against the Riccati method and the stated accuracy, both relative.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from run import build_problem  # noqa: E402

import lmi_gimc as lg  # noqa: E402
import lmi_gimc.synthesis.lmi.gamma as gamma_stage  # noqa: E402


def _first_run_only() -> None:
    run_passes = gamma_stage._run_passes

    def one_run(st, base, *, congruence, **kw):
        if not congruence:  # the second run: no passes
            return {"passes": [], "solved": [], "lower": None, "last": {}, "first": None}
        return run_passes(st, base, congruence=congruence, **kw)

    gamma_stage._run_passes = one_run


def main(argv) -> int:
    mode, specs = argv[0], argv[1:]
    if mode not in ("one", "two"):
        print("usage: lmi_second_run.py one|two n:seed ...", file=sys.stderr)
        return 2
    if mode == "one":
        _first_run_only()
    warnings.simplefilter("ignore")
    for spec in specs:
        n, seed = (int(x) for x in spec.split(":"))
        P, ny, nu, _ = build_problem({"random": n, "seed": seed})
        ric = lg.hinfsyn(P, ny, nu, method="riccati").gamma_opt
        t0 = time.perf_counter()
        d = lg.hinfsyn(P, ny, nu, method="lmi", use_cache=False)
        print(f"{mode} {n}:{seed} {time.perf_counter() - t0:.2f} s, error "
              f"{abs(d.gamma_opt - ric) / ric:.1e}, stated accuracy "
              f"{d.gamma_opt_accuracy / d.gamma_opt:.1e}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
