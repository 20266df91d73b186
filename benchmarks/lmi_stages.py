"""Where the LMI design's time goes, stage by stage, on the scaling plants of run.py.

For each n: the γ_opt passes (count, Clarabel statuses, iterations, solve time, and the time
spent in passes after the first that moved γ_opt by less than 1e-5 relative), the controller
stage (the rest of the synthesis time), the verification, and the Riccati design's time and
γ_opt beside it.

    OPENBLAS_NUM_THREADS=1 python benchmarks/lmi_stages.py [--interface ipm] 12 16 24 32

A size ``n:seed`` takes the scaling plant of that seed (default: seed = n);
``--first-run-only`` designs with ``gamma_runs=1`` (the γ stage without its second run),
to measure what that run buys (benchmarks/RESULTS.md, "What the second γ run buys").

The peak RSS column is the process's peak so far (``ru_maxrss``, in KiB on Linux; run one
size per process to attribute it to that size).

``--interface`` is the LMI method's (``auto`` by default: the structured interior point
from ``IPM_MIN_STATES`` states on, Clarabel below); the status column then counts the
statuses of either solver.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from run import build_problem  # noqa: E402

import lmi_gimc as lg  # noqa: E402


def _passes(info) -> tuple[int, str, int, float, float]:
    """(count, statuses, iterations, solve time, time of passes that moved γ < 1e-5) of
    the passes solved (a second run's first pass is the first run's, not solved again)."""
    passes = [p for p in info["gamma_passes"] if not p.get("reused")]
    statuses = Counter(p.get("solver_solver_status", p["status"]) for p in passes)
    its = sum(int(p.get("solver_iterations") or 0) for p in passes)
    solve = sum(float(p.get("solve_time") or 0.0) for p in passes)
    idle = 0.0
    for prev, p in zip(passes, passes[1:], strict=False):
        if p.get("gamma") is None or prev.get("gamma") is None:
            continue  # a pass without a solution
        if abs(p["gamma"] - prev["gamma"]) <= 1e-5 * abs(prev["gamma"]):
            idle += float(p.get("solve_time") or 0.0)
    text = ", ".join(f"{k} {v}" for k, v in statuses.most_common())
    return len(passes), text, its, solve, idle


def stage_row(n: int, seed: int, interface: str = "auto", gamma_runs: int = 2) -> str:
    P, ny, nu, _ = build_problem({"random": n, "seed": seed})
    t0 = time.perf_counter()
    d = lg.hinfsyn(P, ny, nu, method="lmi", interface=interface, gamma_runs=gamma_runs)
    t_lmi = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = lg.hinfsyn(P, ny, nu, method="riccati")
    t_ric = time.perf_counter() - t0
    count, statuses, its, solve, idle = _passes(d.info)
    controller = d.info["synthesis_time"] - solve
    gap = abs(d.gamma_opt - r.gamma_opt) / r.gamma_opt
    return (f"| {n} | {d.info['interface']} | {t_lmi:.2f} | {count} ({statuses}) | {its} | "
            f"{solve:.2f} | {idle:.2f} | {controller:.2f} | {d.info['verify_time']:.3f} | "
            f"{t_ric:.3f} | {gap:.1e} | {d.gamma_opt_accuracy / d.gamma_opt:.1e} |")


def main(argv) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sizes", nargs="*", default=["12", "16", "24"],
                    help="n or n:seed (default seed = n)")
    ap.add_argument("--interface", default="auto", help="the LMI method's interface")
    ap.add_argument("--first-run-only", action="store_true", help="design with gamma_runs=1")
    args = ap.parse_args(argv)
    try:
        specs = [tuple(int(x) for x in a.split(":")) for a in args.sizes]
    except ValueError:
        ap.error(f"sizes are n or n:seed, got {args.sizes}")
    print("| n | interface | LMI total (s) | γ_opt passes (status) | iterations | passes' "
          "solve (s) | of which passes moving γ < 1e-5 (s) | controller stage (s) | verify "
          "(s) | Riccati (s) | |γ_LMI − γ_Ric|/γ_Ric | stated accuracy / γ_opt | peak RSS "
          "(MiB) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for spec in specs:
        n, seed = spec[0], spec[-1]
        row = stage_row(n, seed=seed, interface=args.interface,
                        gamma_runs=1 if args.first_run_only else 2)
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
        print(f"{row} {rss:.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
