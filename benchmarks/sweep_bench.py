"""Per-point cost of a sweep against a naive rebuild and against the bare solver time.

The sweep re-solves one compiled problem per LMI structure (the LMI method caches its
compiled problems per process, keyed by the LMI sizes; with Clarabel's direct interface,
the default, the conic data go to Clarabel without cvxpy); a *naive rebuild* builds and
canonicalises fresh cvxpy problems at every point (``interface="cvxpy", use_cache=False``);
the *bare solve* is the time spent inside the solver (``Design.info["solve_time"]``:
Clarabel's ``solve`` — through cvxpy, its ``solve_via_data`` —, summed over the method's
solves). Target: the sweep's per-point synthesis time within 1.5× of the bare solve.

The sweep runs W1.dc_gain over N log-spaced values on the regular seed variant (W2 = 0.1),
serially in this process (so the compile cache is the one measured), with the GIMC analysis
of every point as a sweep computes it by default, ``--repeat`` times. Markdown to stdout
(and ``--out``).

Usage::

    python benchmarks/sweep_bench.py [--points 24] [--repeat 3] [--methods lmi,youla]
        [--no-analyse] [--no-naive] [--problem problems/sp_example_3_8_mimo.toml]
        [--set NAME=VALUE | --as-is] [--axis AXIS] [--out benchmarks/SWEEP.md]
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


def _paired(warm, num: str, den: str = "solve_time") -> float:
    """Median over points of num/den measured in the same row (drift of a shared
    machine's speed cancels out of each ratio)."""
    r = (warm[num] / warm[den]).replace([float("inf")], float("nan")).dropna()
    return float(r.median()) if len(r) else float("nan")


def bench_method(problem, axis: str, method: str, analyse: bool, naive: bool) -> dict:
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
    # the first point compiles (and computes the PI loop's robust stability): it is left
    # out of the medians, whether or not it succeeded
    first = df["point"].iloc[0]
    warm = good[good["point"] != first]
    if len(warm) == 0:
        warm = good
    res.update(
        first_synthesis=(float(good["synthesis_time"].iloc[0])
                         if good["point"].iloc[0] == first else float("nan")),
        synthesis=_median(warm["synthesis_time"]),
        compile=_median(warm["compile_time"]),
        solve=_median(warm["solve_time"]),
        verify=_median(warm["verify_time"]),
        analysis=_median(warm["analysis_time"]) if analyse else float("nan"),
        total=_median(warm["total_time"]),
        synthesis_ratio=_paired(warm, "synthesis_time"),
        row_ratio=_paired(warm, "total_time"),
    )
    if method == "lmi" and naive:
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
                   naive_solve=_median(naive_solve),
                   naive_ratio=statistics.median(w / s for w, s in
                                                 zip(naive_wall, naive_solve, strict=True)
                                                 if s > 0) if naive_wall else float("nan"))
    return res


def _spread(runs: list[dict], key: str, spec: str = ".2f", unit: str = "×") -> str:
    """Median over the repeats, with their range when there are several."""
    xs = [r[key] for r in runs if key in r and r[key] == r[key]]
    if not xs:
        return "—"
    med = format(statistics.median(xs), spec) + unit
    if len(xs) == 1:
        return med
    return f"{med} [{format(min(xs), spec)}–{format(max(xs), spec)}]"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=24)
    ap.add_argument("--repeat", type=int, default=3,
                    help="independent repetitions of each sweep (median and range reported)")
    ap.add_argument("--methods", default="lmi,youla")
    ap.add_argument("--no-analyse", dest="analyse", action="store_false",
                    help="leave out the GIMC loop analysis of each point (a sweep's default "
                         "computes it: robust stability, rejection, the time response)")
    ap.add_argument("--no-naive", dest="naive", action="store_false",
                    help="skip the naive-rebuild comparison")
    ap.add_argument("--problem", default="problems/hydraulic_actuator.toml",
                    help="problem file (relative to the repository root)")
    ap.add_argument("--set", action="append", default=None, metavar="NAME=VALUE",
                    help="fixed parameter of the base problem (repeatable; default for the "
                         "seed problem: W2.constant=0.1, the regular variant)")
    ap.add_argument("--as-is", action="store_true",
                    help="the problem file as it is (for the seed: the singular W2-free "
                         "problem)")
    ap.add_argument("--axis", default="W1.dc_gain=10:1000:log{points}",
                    help="sweep axis; {points} is replaced by --points")
    ap.add_argument("--out", default=None, help="also write the markdown to this file")
    args = ap.parse_args(argv)
    fixed = args.set
    if fixed is None:
        fixed = ["W2.constant=0.1"] if (args.problem.endswith("hydraulic_actuator.toml")
                                        and not args.as_is) else []
    params = {}
    for item in fixed:
        name, _, value = item.partition("=")
        params[name.strip()] = float(value)
    problem = load_problem(ROOT / args.problem)
    if params:
        problem = problem.with_params(params)
    axis = args.axis.format(points=args.points)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    runs: dict[str, list[dict]] = {m: [] for m in methods}
    for _ in range(max(1, args.repeat)):
        for m in methods:
            runs[m].append(bench_method(problem, axis, m, args.analyse, args.naive))
    base = ", ".join(f"{k} = {v:g}" for k, v in params.items()) or "as in the file"
    out = [f"## Sweep per-point cost ({args.problem}, {axis}, {base}, serial, "
           f"{'with' if args.analyse else 'without'} the GIMC analysis, "
           f"{max(1, args.repeat)} repetition(s))", "",
           "| method | ok / points | synthesis per point [s] | bare solve [s] | **synthesis / "
           "bare** | verify [s] | analysis per point [s] | row per point [s] | row / bare | "
           "naive rebuild per point [s] | naive / bare | first point synthesis [s] |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in methods:
        rs = runs[m]
        ok = " ".join(sorted({f"{r['ok']} / {r['points']}" for r in rs}))
        if not any("synthesis" in r for r in rs):
            out.append(f"| {m} | {ok} | — | — | — | — | — | — | — | — | — | — |")
            continue
        out.append(
            f"| {m} | {ok} | {_spread(rs, 'synthesis', '.4f', '')} | "
            f"{_spread(rs, 'solve', '.4f', '')} | **{_spread(rs, 'synthesis_ratio')}** | "
            f"{_spread(rs, 'verify', '.4f', '')} | {_spread(rs, 'analysis', '.4f', '')} | "
            f"{_spread(rs, 'total', '.4f', '')} | {_spread(rs, 'row_ratio')} | "
            f"{_spread(rs, 'naive', '.4f', '')} | {_spread(rs, 'naive_ratio')} | "
            f"{_spread(rs, 'first_synthesis', '.3f', '')} |")
    out += ["", "Medians over the points after the first (the first compiles); with several "
            "repetitions, the median of the repetitions' figures and [their range]. Ratios "
            "are medians of per-point ratios (numerator and denominator measured in the same "
            "row, so a shared machine's drifting speed cancels). *synthesis*: wall time of "
            "the method call inside the sweep, verification included (the exact H∞ norm of "
            "the closed loop); *bare solve*: time inside the solver (Clarabel's setup and "
            "solve, summed over the method's solves); *analysis*: the GIMC loop figures of "
            "the row (robust stability of the GIMC and the PI loop — the PI one computed "
            "once per (G_N, K0, uncertainty) —, rejection improvement, the scenario's time "
            "response); *row*: everything the sweep spends on the point (rebuilding the "
            "Problem from plain data, the generalized plant, synthesis, analysis); *naive "
            "rebuild*: the same synthesis with fresh cvxpy problems (interface='cvxpy', "
            "use_cache=False). Target of the issue: synthesis within 1.5× of the bare solve."]
    for m in methods:
        for reason in sorted({x for r in runs[m] for x in r["reasons"]}):
            out.append(f"\n{m}: {reason}")
    text = "\n".join(out)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
