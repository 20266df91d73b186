"""Riccati γ_opt and its stated accuracy against a stored correctness campaign.

Re-runs ``method="riccati"`` on every draw the campaign's Riccati run solved and checks
the bracket ``[γ_opt − accuracy, γ_opt + accuracy]`` against the campaign's evidence:
the smallest verified norm of any method's controller (an upper bound on the optimum)
and the sound lower bound of ``gamma_lower_bound``. A draw is *wrong* when the bracket
misses either, as in ``benchmarks/stress.py``.

    python benchmarks/riccati_bracket.py                       # the stored b23f7fc runs
    python benchmarks/riccati_bracket.py RAW.jsonl[.gz] ...    # from stress.py --raw
"""

from __future__ import annotations

import gzip
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import lmi_gimc as lg
from lmi_gimc.population import draw_problem

HERE = Path(__file__).parent
DEFAULT = sorted((HERE / "data").glob("stress_b23f7fc_*.jsonl.gz"))
NORM_RTOL = 1e-9  # ten times stricter than benchmarks/stress.py (1e-8)


def _records(paths):
    for path in paths:
        opener = gzip.open if str(path).endswith(".gz") else open
        with opener(path, "rt") as fh:
            for line in fh:
                yield json.loads(line)


def _run(rec) -> dict:
    p = draw_problem(rec["seed"])
    t = time.perf_counter()
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    t = time.perf_counter() - t
    g, a = d.gamma_opt, d.gamma_opt_accuracy
    best, lower = rec["best_verified"], rec["lower"]
    wrong = g - a > best * (1 + NORM_RTOL) or g + a < lower * (1 - NORM_RTOL)
    return {"seed": rec["seed"], "rel_acc": a / g if g > 0 else a, "wrong": bool(wrong),
            "time": t}


def main(argv) -> int:
    paths = [Path(a) for a in argv] or DEFAULT
    warnings.simplefilter("ignore")
    rows, failed = [], []
    for rec in _records(paths):
        if rec["results"].get("riccati", {}).get("status") != "ok":
            continue
        try:
            rows.append(_run(rec))
        except lg.LmiGimcError as err:
            failed.append((rec["seed"], str(err).splitlines()[0][:100]))
    acc = np.array([r["rel_acc"] for r in rows])
    q = np.quantile(acc, [0.5, 0.9, 0.99])
    print(f"draws {len(rows) + len(failed)}; failed {len(failed)} {failed[:5]}")
    print(f"wrong {sum(r['wrong'] for r in rows)}: {[r['seed'] for r in rows if r['wrong']]}")
    print(f"stated accuracy / gamma_opt: median {q[0]:.1e}, 90% {q[1]:.1e}, 99% {q[2]:.1e};"
          f" above 1e-3: {int(np.sum(acc > 1e-3))}")
    print(f"median time {np.median([r['time'] for r in rows]) * 1e3:.1f} ms")
    return 1 if failed or any(r["wrong"] for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
