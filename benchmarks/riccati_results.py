"""Every Riccati design of a population, as JSON, to compare two commits draw by draw.

    PYTHONPATH=<tree A> python benchmarks/riccati_results.py 500 1 a.json
    PYTHONPATH=<tree B> python benchmarks/riccati_results.py 500 1 b.json
    python benchmarks/riccati_results.py --compare a.json b.json

Per draw: ``[gamma_opt, gamma_opt_accuracy, gamma, iterations, level_raises]``, or the
exception's class and message for a refusal. ``--compare`` counts the draws whose records
are identical and lists the largest relative changes of γ_opt and of the exact norm.
"""

from __future__ import annotations

import json
import sys
import warnings

import lmi_gimc as lg
from lmi_gimc.population import draw_population


def _record(p) -> list:
    try:
        d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    except lg.LmiGimcError as err:
        return [type(err).__name__, str(err)[:80]]
    return [d.gamma_opt, d.gamma_opt_accuracy, d.gamma, d.info["iterations"],
            d.info["level_raises"]]


def _compare(path_a: str, path_b: str) -> int:
    with open(path_a, encoding="utf-8") as fa, open(path_b, encoding="utf-8") as fb:
        a, b = json.load(fa), json.load(fb)
    same = sum(a[k] == b.get(k) for k in a)
    changes = []
    for k in a:
        x, y = a[k], b.get(k)
        if y is None or isinstance(x[0], str) or isinstance(y[0], str):
            continue
        changes.append((abs(y[0] - x[0]) / abs(x[0]) if x[0] else 0.0,
                        abs(y[2] - x[2]) / abs(x[2]) if x[2] else 0.0, k))
    print(f"{same} of {len(a)} draws identical")
    for dg, dn, k in sorted(changes, reverse=True)[:5]:
        if dg or dn:
            print(f"  {k}: gamma_opt {dg:.1e}, exact norm {dn:.1e} (relative)")
    return 0


def main(argv) -> int:
    if argv and argv[0] == "--compare":
        return _compare(argv[1], argv[2])
    n, seed, out = int(argv[0]), int(argv[1]), argv[2]
    warnings.simplefilter("ignore")
    records = {str(p.seed): _record(p) for p in draw_population(n, seed)}
    with open(out, "w", encoding="utf-8") as f:
        json.dump(records, f)
    print(f"{lg.__file__}: {len(records)} draws of seed {seed} -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
