"""Per-point cost of a sweep against a naive rebuild and against the bare solver time.

The sweep re-solves one compiled problem per LMI structure (the LMI method caches its
compiled problems per process, keyed by the LMI sizes; with Clarabel's direct interface,
the default, the conic data go to Clarabel without cvxpy); a *naive rebuild* builds and
canonicalises fresh cvxpy problems at every point (``interface="cvxpy", use_cache=False``);
the *bare solve* is the time spent inside the solver (``Design.info["solve_time"]``:
Clarabel's ``solve`` — through cvxpy, its ``solve_via_data`` —, summed over the method's
solves). Target: the sweep's per-point synthesis time within 1.5× of the bare solve.

The sweep runs W1.dc_gain over N log-spaced values on the regular seed variant (W2 = 0.1),
serially in this process (so the compile cache is the one measured). Markdown to stdout.

Usage::

    python benchmarks/sweep_bench.py [--points 8] [--methods lmi,youla] [--analyse]
        [--problem problems/sp_example_3_8_mimo.toml] [--set NAME=VALUE] [--axis AXIS]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from lmi_gimc import hinfsyn  # noqa: E402
from lmi_gimc.gimc_design import problem_plant  # noqa: E402
from lmi_gimc.problem import load_problem  # noqa: E402
from lmi_gimc.sweep import run_sweep, sweep_points  # noqa: E402


def _median(xs):
    xs = [x for x in xs if x == x]  # drop NaN
    return statistics.median(xs) if xs else float("nan")


def _fmt(x, spec=".4f"):
    return "—" if x != x else format(x, spec)


def bench_method(problem, axis: str, method: str, analyse: bool) -> dict:
    if method == "lmi":
        from lmi_gimc.synthesis import lmi

        lmi.clear_cache()  # measure the first compile too
    t0 = time.perf_counter()
    df = run_sweep(problem, [axis], (method,), executor="serial", progress=False,
                   analyse=analyse)
    wall = time.perf_counter() - t0
    good = df[df["status"].isin(["ok", "unverified"])]
    res = {"method": method, "points": len(df), "ok": int((df["status"] == "ok").sum()),
           "wall_per_point": wall / len(df), "reasons": sorted(set(df["reason"].dropna()))}
    if len(good) == 0:
        return res
    warm = good.iloc[1:] if len(good) > 1 else good  # the first point compiles
    res.update(
        first_synthesis=float(good["synthesis_time"].iloc[0]),
        synthesis=_median(warm["synthesis_time"]),
        compile=_median(warm["compile_time"]),
        solve=_median(warm["solve_time"]),
        verify=_median(warm["verify_time"]),
        total=_median(warm["total_time"]),
        overhead=_median(warm["total_time"] - warm["synthesis_time"]
                         - warm["analysis_time"].fillna(0.0)),
    )
    if method == "lmi":
        naive_wall, naive_compile, naive_solve = [], [], []
        for params in sweep_points(problem, [axis])[1:]:
            P, nmeas, ncon, _ = problem_plant(problem.with_params(params))
            t = time.perf_counter()
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    d = hinfsyn(P, nmeas, ncon, method="lmi", use_cache=False,
                                interface="cvxpy")
            except Exception:  # noqa: BLE001 - a failing point is left out of the timing
                continue
            naive_wall.append(time.perf_counter() - t)
            naive_compile.append(d.info["compile_time"])
            naive_solve.append(d.info["solve_time"])
        res.update(naive=_median(naive_wall), naive_compile=_median(naive_compile),
                   naive_solve=_median(naive_solve))
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=8)
    ap.add_argument("--methods", default="lmi,youla")
    ap.add_argument("--analyse", action="store_true",
                    help="include the GIMC loop analysis in each point")
    ap.add_argument("--problem", default="problems/hydraulic_actuator.toml",
                    help="problem file (relative to the repository root)")
    ap.add_argument("--set", action="append", default=None, metavar="NAME=VALUE",
                    help="fixed parameter of the base problem (repeatable; default for the "
                         "seed problem: W2.constant=0.1, the regular variant)")
    ap.add_argument("--axis", default="W1.dc_gain=10:1000:log{points}",
                    help="sweep axis; {points} is replaced by --points")
    args = ap.parse_args(argv)
    fixed = args.set
    if fixed is None:
        fixed = ["W2.constant=0.1"] if args.problem.endswith("hydraulic_actuator.toml") else []
    params = {}
    for item in fixed:
        name, _, value = item.partition("=")
        params[name.strip()] = float(value)
    problem = load_problem(ROOT / args.problem)
    if params:
        problem = problem.with_params(params)
    axis = args.axis.format(points=args.points)
    rows = [bench_method(problem, axis, m.strip(), args.analyse)
            for m in args.methods.split(",") if m.strip()]
    base = ", ".join(f"{k} = {v:g}" for k, v in params.items()) or "as in the file"
    print(f"## Sweep per-point cost ({args.problem}, {axis}, {base}, serial, "
          f"{'with' if args.analyse else 'without'} GIMC analysis)\n")
    print("| method | ok / points | first point synthesis [s] | sweep synthesis per point "
          "[s] | naive rebuild per point [s] | bare solve [s] | compile (sweep / naive) [s] "
          "| verify [s] | sweep overhead [s] | sweep / bare | naive / bare | wall per point [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if "synthesis" not in r:
            print(f"| {r['method']} | {r['ok']} / {r['points']} | — | — | — | — | — | — | — | — "
                  f"| — | {r['wall_per_point']:.3f} |")
            continue
        naive = r.get("naive", float("nan"))
        print(f"| {r['method']} | {r['ok']} / {r['points']} | {r['first_synthesis']:.3f} | "
              f"{r['synthesis']:.4f} | {_fmt(naive)} | {r['solve']:.4f} | "
              f"{_fmt(r['compile'])} / {_fmt(r.get('naive_compile', float('nan')))} | "
              f"{_fmt(r['verify'])} | {_fmt(r['overhead'])} | {r['synthesis'] / r['solve']:.2f}× | "
              f"{_fmt(naive / r['solve'], '.2f')}{'×' if naive == naive else ''} | "
              f"{r['wall_per_point']:.3f} |")
    print("\nMedians over the points after the first (the first compiles). *sweep synthesis*: "
          "wall time of the method call inside the sweep (verification included); *naive "
          "rebuild*: the same call with fresh cvxpy problems (interface='cvxpy', "
          "use_cache=False); *bare solve*: time inside the solver (Clarabel's solve, "
          "summed over the method's solves); *sweep overhead*: the row's time outside the "
          "method call (rebuilding the Problem from plain data, the generalized plant); "
          "*wall per point*: the whole sweep divided by its points. The gap between *sweep "
          "synthesis* and *bare solve* is spent inside the method (building the LMI data, "
          "the final verification), not by the sweep.")
    for r in rows:
        for reason in r["reasons"]:
            print(f"\n{r['method']}: {reason}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
