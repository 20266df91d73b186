"""Randomized correctness campaign: every method against slycot and against each other.

Usage::

    python benchmarks/stress.py N SEED [--jobs 2] [--timeout 60] [--methods ...]
                                       [--out benchmarks/STRESS.md] [--raw FILE.jsonl]
    python benchmarks/stress.py N SEED --reclassify FILE.jsonl[.gz] [--out ...]

Draws ``N`` problems from :func:`lmi_gimc.population.draw_population` (``N``, ``SEED``),
runs every method on each in a worker process with a time limit (slycot only on the
regular draws: on singular ones SB10AD's downward γ scan runs for minutes), and writes a
markdown report (``--out``). A method's result on a problem is

* **wrong** when ``gamma_opt − accuracy`` lies above the exact norm of a verified
  stabilising controller (from any method) by more than ``NORM_RTOL``, or
  ``gamma_opt + accuracy`` below the sound lower bound
  (:func:`lmi_gimc.synthesis.riccati.gamma_lower_bound`) by more than ``NORM_RTOL``;
* **inaccurate** when ``|gamma_opt − reference|`` exceeds the stated accuracy or
  ``REL_TOL·reference``; the reference is the consensus of the methods whose γ_opt agree
  within ``REL_TOL`` (at least two of lmi, riccati, slycot whose own controllers
  verify), the most accurate of them;
* **failed** on an exception other than a documented refusal (``AssumptionError`` of the
  Riccati method on a singular problem, of any method on a plant that is not
  stabilisable or not detectable; slycot's refusals are counted as refusals too);
* **timed out** past ``--timeout`` seconds (the worker is killed and replaced).

The Youla design (no γ_opt over all controllers) is judged by its *gap*: its verified exact
norm over the reference, minus 1; on a draw without a reference (a singular draw, where
Riccati refuses and slycot is not run) over the LMI's γ_opt, the infimum; draws more than
1 % above are listed. ``--reclassify`` judges an earlier ``--raw`` file again without
running anything.

The delivered controller of every method is verified the same way
(:func:`lmi_gimc.verify_controller`: closed-loop eigenvalues and the exact H∞ norm).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import gzip
import json
import math
import multiprocessing as mp
import os
import platform
import statistics
import sys
import time
import traceback
import warnings
from collections import Counter
from multiprocessing.connection import wait
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: slack on the exact-norm comparisons: hinf_norm's accuracy on ill-conditioned loops
NORM_RTOL = 1e-8
#: relative agreement of a consensus and the accuracy every γ_opt is held to
REL_TOL = 1e-5
METHODS = ("lmi", "riccati", "youla", "slycot")
REFERENCE_METHODS = ("riccati", "slycot", "lmi")


# ---------------------------------------------------------------------------------------
# Worker side
# ---------------------------------------------------------------------------------------
def _slycot_design(p):
    """control.hinfsyn (SB10AD) on P, or on its bilinear continuous equivalent."""
    import control as ct

    from lmi_gimc.synthesis.riccati import bilinear_to_continuous, bilinear_to_discrete

    discrete = p.plant.dt not in (0, None)
    Pc = bilinear_to_continuous(p.plant) if discrete else p.plant
    K, _, gam, _ = ct.hinfsyn(Pc, p.nmeas, p.ncon)
    if discrete:
        K = bilinear_to_discrete(K, p.plant.dt)
    return K, float(gam)


def _run(seed: int, method: str) -> dict:
    import lmi_gimc as lg
    from lmi_gimc.population import draw_problem

    p = draw_problem(seed)
    out: dict = {"seed": seed, "method": method}
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if method == "slycot":
                K, gam = _slycot_design(p)
                out["time"] = time.perf_counter() - t0
                v = lg.verify_controller(p.plant, K, p.nmeas, p.ncon)
                out.update(status="ok", gamma_opt=gam, accuracy=1.5e-8 * gam,
                           gamma=v["gamma"], stable=v["stable"])
            else:
                d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method=method)
                out["time"] = time.perf_counter() - t0
                out.update(status="ok", gamma_opt=d.gamma_opt,
                           accuracy=d.gamma_opt_accuracy, gamma=d.gamma, stable=d.stable,
                           target=d.gamma_target)
        except Exception as err:  # classified by the parent
            out["time"] = time.perf_counter() - t0
            out.update(status="error", error_type=type(err).__name__,
                       error=str(err).splitlines()[0][:300],
                       library_error=isinstance(err, lg.LmiGimcError),
                       refusal=_is_refusal(method, err),
                       where=traceback.format_exc().strip().splitlines()[-3][:200])
    out["warnings"] = sorted({str(w.message).splitlines()[0][:120] for w in caught})
    return out


def _is_refusal(method: str, err: Exception) -> bool:
    """A documented refusal: the Riccati method on a singular problem, any method on a
    plant that no controller stabilises (stabilisability/detectability fail)."""
    import lmi_gimc as lg

    if isinstance(err, lg.AssumptionError) and all(
            a.needed_by == "all" for a in err.assumptions):
        return True
    if method == "riccati":
        return isinstance(err, lg.AssumptionError)
    if method == "youla":
        return isinstance(err, lg.AssumptionError | lg.ProblemError)
    return method == "slycot"


def _worker(conn) -> None:
    while True:
        task = conn.recv()
        if task is None:
            return
        conn.send(_run(*task))


# ---------------------------------------------------------------------------------------
# Parent side: a pool of killable workers
# ---------------------------------------------------------------------------------------
class _Pool:
    """Worker processes that each run one task at a time and are killed past a limit."""

    def __init__(self, jobs: int, timeout: float):
        self.ctx = mp.get_context("spawn")
        self.timeout = timeout
        self.slots = [self._spawn() for _ in range(jobs)]

    def _spawn(self):
        parent, child = self.ctx.Pipe()
        proc = self.ctx.Process(target=_worker, args=(child,), daemon=True)
        proc.start()
        return {"proc": proc, "conn": parent, "task": None, "start": 0.0}

    def run(self, tasks, on_result) -> None:
        pending = list(tasks)
        while pending or any(s["task"] for s in self.slots):
            for s in self.slots:
                if s["task"] is None and pending:
                    s["task"], s["start"] = pending.pop(0), time.monotonic()
                    s["conn"].send(s["task"])
            busy = [s for s in self.slots if s["task"]]
            ready = wait([s["conn"] for s in busy], timeout=0.5)
            for s in busy:
                if s["conn"] in ready:
                    try:
                        on_result(s["conn"].recv())
                    except EOFError:  # the worker died
                        on_result(self._lost(s, "crashed"))
                    s["task"] = None
                elif time.monotonic() - s["start"] > self.timeout:
                    on_result(self._lost(s, "timeout"))
                    s["task"] = None

    def _lost(self, slot, status: str) -> dict:
        seed, method = slot["task"]
        slot["proc"].kill()
        slot["proc"].join()
        fresh = self._spawn()
        slot.update(proc=fresh["proc"], conn=fresh["conn"])
        return {"seed": seed, "method": method, "status": status,
                "time": time.monotonic() - slot["start"]}

    def close(self) -> None:
        for s in self.slots:
            try:
                s["conn"].send(None)
            except (BrokenPipeError, OSError):
                pass
            s["proc"].join(timeout=5)
            if s["proc"].is_alive():
                s["proc"].kill()


# ---------------------------------------------------------------------------------------
# Classification
# ---------------------------------------------------------------------------------------
def _ok(r) -> bool:
    return r is not None and r.get("status") == "ok"


def _consensus(res: dict) -> float | None:
    """The most accurate γ_opt of the largest group (≥ 2) of agreeing reference methods
    whose own controllers verify (a γ whose controller is unstable is not evidence)."""
    vals = [(m, res[m]["gamma_opt"], res[m]["accuracy"] or 0.0) for m in REFERENCE_METHODS
            if _ok(res.get(m)) and res[m].get("stable")
            and math.isfinite(res[m]["gamma_opt"])]
    best: list = []
    for _, g, _ in vals:
        group = [v for v in vals if abs(v[1] - g) <= REL_TOL * max(abs(g), 1e-300)]
        if len(group) > len(best):
            best = group
    if len(best) < 2:
        return None
    return min(best, key=lambda v: v[2])[1]


def _lower_bound(seed: int) -> float:
    from lmi_gimc.population import draw_problem
    from lmi_gimc.synthesis.riccati import gamma_lower_bound

    p = draw_problem(seed)
    return float(gamma_lower_bound(p.plant, p.nmeas, p.ncon)["bound"])


def _youla_base(res: dict, ref, best: float):
    """What the Youla design's exact norm is measured against: the consensus reference;
    on a draw without one (a singular draw: no Riccati, no slycot) the LMI's γ_opt, the
    only infimum computed there; else the best verified norm (None if none)."""
    if ref is not None:
        return ref
    lmi = res.get("lmi", {})
    if _ok(lmi) and math.isfinite(lmi.get("gamma_opt") or math.nan):
        return lmi["gamma_opt"]
    return best if math.isfinite(best) else None


def classify(res: dict, lower: float) -> dict:
    """Per method: the verdicts of the module docstring, and the reference used."""
    verified = [r["gamma"] for r in res.values()
                if _ok(r) and r.get("stable") and math.isfinite(r["gamma"])]
    best = min(verified) if verified else math.inf
    ref = _consensus(res)
    verdicts = {}
    for m, r in res.items():
        v = {"status": r["status"], "wrong": False, "inaccurate": False, "error_rel": None}
        if r["status"] == "error":
            v["status"] = "refused" if r.get("refusal") else "failed"
        elif _ok(r):
            g, acc = r["gamma_opt"], r["accuracy"] or 0.0
            if m != "youla":
                v["wrong"] = bool(g - acc > best * (1 + NORM_RTOL)
                                  or g + acc < lower * (1 - NORM_RTOL))
                if ref is not None:
                    err = abs(g - ref)
                    v["error_rel"] = err / ref if ref > 0 else err
                    v["inaccurate"] = bool(err > acc * (1 + 1e-9) or err > REL_TOL * ref)
            else:
                base = _youla_base(res, ref, best)
                if base is not None:
                    v["base"] = base
                    v["gap"] = r["gamma"] / base - 1 if base > 0 else math.inf
            if not r.get("stable"):
                v["status"] = "unstable"
        verdicts[m] = v
    return {"reference": ref, "best_verified": best, "lower": lower, "verdicts": verdicts}


# ---------------------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------------------
def _quantiles(xs) -> str:
    if not xs:
        return "—"
    xs = sorted(xs)
    q = [xs[int(round(f * (len(xs) - 1)))] for f in (0.5, 0.9, 0.99)]
    return f"{q[0]:.1e} / {q[1]:.1e} / {q[2]:.1e} / {xs[-1]:.1e}"


def _method_table(methods, problems) -> list[str]:
    lines = ["| method | ran | ok | refused | **wrong** | **inaccurate** | **failed** | "
             "unstable | **timed out** | median time (s) | worst time (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in methods:
        c = Counter()
        times = []
        for pr in problems:
            v = pr["verdicts"].get(m)
            if v is None:
                continue
            c["ran"] += 1
            c[v["status"]] += 1
            c["wrong"] += v["wrong"]
            c["inaccurate"] += v["inaccurate"]
            r = pr["results"][m]
            if r["status"] == "ok":
                times.append(r["time"])
        med = f"{statistics.median(times):.4f}" if times else "—"
        worst = f"{max(times):.3f}" if times else "—"
        lines.append(f"| {m} | {c['ran']} | {c['ok']} | {c['refused']} | {c['wrong']} | "
                     f"{c['inaccurate']} | {c['failed'] + c['crashed']} | {c['unstable']} | "
                     f"{c['timeout']} | {med} | {worst} |")
    return lines


def _pair_errors(problems, a: str, b: str, *, trusted_b: bool = False) -> list[float]:
    """|γ_a − γ_b|/γ_b; ``trusted_b``: only where b's own controller verifies at its γ
    (stable, exact norm ≤ γ_b(1 + 1e-6)) and b's γ is not wrong."""
    out = []
    for pr in problems:
        ra, rb = pr["results"].get(a), pr["results"].get(b)
        if not (_ok(ra) and _ok(rb) and rb["gamma_opt"] > 0):
            continue
        if trusted_b and not (rb.get("stable") and rb["gamma"] <= rb["gamma_opt"] * (1 + 1e-6)
                              and not pr["verdicts"][b]["wrong"]):
            continue
        out.append(abs(ra["gamma_opt"] - rb["gamma_opt"]) / rb["gamma_opt"])
    return out


def _speed_lines(problems, methods) -> list[str]:
    lines = []
    if "slycot" not in methods:
        return lines
    for m in methods:
        if m == "slycot":
            continue
        ratios = [pr["results"][m]["time"] / pr["results"]["slycot"]["time"]
                  for pr in problems
                  if _ok(pr["results"].get(m)) and _ok(pr["results"].get("slycot"))]
        if ratios:
            slower = sum(r > 1 for r in ratios)
            lines.append(f"| {m} / slycot | {statistics.median(ratios):.2f} | "
                         f"{max(ratios):.2f} | {slower} of {len(ratios)} |")
    if lines:
        lines = ["| time ratio | median | worst | problems slower than slycot |",
                 "|---|---|---|---|"] + lines
    return lines


def _listing(problems, methods, limit: int = 25) -> list[str]:
    rows = []
    for pr in problems:
        for m in methods:
            v = pr["verdicts"].get(m)
            if v is None:
                continue
            bad = v["wrong"] or v["inaccurate"] or v["status"] in (
                "failed", "crashed", "timeout", "unstable")
            if not bad:
                continue
            r = pr["results"][m]
            what = ("wrong" if v["wrong"] else "inaccurate" if v["inaccurate"]
                    else v["status"])
            detail = (r.get("error") or "") if r["status"] == "error" else (
                f"γ_opt {r.get('gamma_opt', math.nan):.7g} ± {r.get('accuracy') or 0:.2g}, "
                f"delivered {r.get('gamma', math.nan):.7g}")
            ref = pr["reference"]
            rows.append(f"| {pr['seed']} | {pr['name']} | {m} | {what} | "
                        f"{'—' if ref is None else f'{ref:.7g}'} | "
                        f"{pr['best_verified']:.7g} | {detail.replace('|', '/')} |")
    if not rows:
        return ["None."]
    head = ["| seed | problem | method | verdict | reference | best verified | detail |",
            "|---|---|---|---|---|---|---|"]
    more = [f"\n({len(rows) - limit} more rows in the raw results)"] if len(rows) > limit else []
    return head + rows[:limit] + more


def _header(args, elapsed: float) -> list[str]:
    import subprocess
    from importlib import metadata
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                                capture_output=True, text=True).stdout.strip()
    except OSError:
        commit = "?"
    versions = ", ".join(f"{p} {metadata.version(p)}" for p in
                         ("numpy", "scipy", "control", "cvxpy", "clarabel", "slycot")
                         if _installed(p))
    return [
        "# Randomized correctness campaign",
        "",
        f"`python benchmarks/stress.py {args.count} {args.seed}"
        f"{'' if args.methods == ','.join(METHODS) else ' --methods ' + args.methods}` at "
        f"commit {commit}, {_dt.date.today()}, {platform.processor() or platform.machine()}"
        f", {os.cpu_count()} cores, {args.jobs} workers, time limit {args.timeout:g} s, "
        f"{elapsed:.0f} s in all. {versions}.",
        "",
        "Problems: `lmi_gimc.population.draw_population(N, SEED)` (its docstring gives the "
        "class). Verdicts as in `benchmarks/stress.py`'s docstring: *wrong* = γ_opt − "
        f"accuracy above a verified controller's exact norm (or γ_opt + accuracy below the "
        f"sound lower bound) by more than {NORM_RTOL:g} relative; *inaccurate* = further "
        f"from the consensus reference than the stated accuracy or {REL_TOL:g} relative; "
        "times are the design call's wall time (verification included; slycot: "
        "`control.hinfsyn` alone).",
        "",
    ]


def _installed(name: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(name) is not None


def _population_lines(problems) -> list[str]:
    c = Counter()
    for pr in problems:
        f = pr["features"]
        c[f"{f['size']}×{f['size']}"] += 1
        c[f["plant"]] += 1
        c[f"time {f['time']}"] += 1
        c["regular" if pr["regular"] else "singular"] += 1
        c[f"W2 {f['W2']}"] += 1
    states = [pr["states"] for pr in problems]
    return [", ".join(f"{k}: {v}" for k, v in sorted(c.items())) +
            f"; states {min(states)}–{max(states)} (median {statistics.median(states):g})."]


def _youla_flagged(problems) -> list[str]:
    """The draws where the Youla design ends more than 1 % above its reference."""
    far = [(pr["verdicts"]["youla"]["gap"], pr) for pr in problems
           if pr["verdicts"].get("youla", {}).get("gap", 0.0) > 0.01]
    if not far:
        return []
    rows = ["", "| seed | problem | Youla exact norm | reference | gap |", "|---|---|---|---|---|"]
    for gap, pr in sorted(far, key=lambda x: -x[0]):
        y, base = pr["results"]["youla"], pr["verdicts"]["youla"]["base"]
        rows.append(f"| {pr['seed']} | {pr['name']} | {y['gamma']:.7g} | {base:.7g} | "
                    f"{gap:+.2%} |")
    return rows


def write_report(args, problems, methods, elapsed: float) -> str:
    lines = _header(args, elapsed)
    lines += ["## Population", ""] + _population_lines(problems) + [""]
    lines += ["## Verdicts per method", ""] + _method_table(methods, problems) + [""]
    if "slycot" in methods:
        lines += [f"slycot is run on the {sum(pr['regular'] for pr in problems)} regular draws "
                  "only: on singular ones SB10AD's downward γ scan runs for minutes.", ""]
    regular = [pr for pr in problems if pr["regular"]]
    lines += ["## Relative γ_opt differences (median / 90 % / 99 % / worst)", "",
              "| pair | problems | distribution |", "|---|---|---|"]
    for a, b in (("riccati", "slycot"), ("lmi", "slycot"), ("lmi", "riccati")):
        if a in methods and b in methods:
            e = _pair_errors(problems, a, b)
            lines.append(f"| {a} vs {b} | {len(e)} | {_quantiles(e)} |")
    if "riccati" in methods and "slycot" in methods:
        e = _pair_errors(problems, "riccati", "slycot", trusted_b=True)
        lines.append(f"| riccati vs slycot where SB10AD's controller verifies at its γ and "
                     f"its γ is not wrong | {len(e)} | {_quantiles(e)} |")
    err = [pr["verdicts"]["lmi"]["error_rel"] for pr in regular
           if "lmi" in pr["verdicts"] and pr["verdicts"]["lmi"]["error_rel"] is not None]
    if err:
        lines.append(f"| lmi vs reference (regular) | {len(err)} | {_quantiles(err)} |")
    if "youla" in methods:
        gaps = [pr["verdicts"]["youla"]["gap"] for pr in problems
                if "gap" in pr["verdicts"].get("youla", {})]
        if gaps:
            within = sum(g <= 0.01 for g in gaps)
            lines += ["", f"Youla: delivered exact norm over the reference − 1 on "
                      f"{len(gaps)} problems: {_quantiles(gaps)}; within 1 %: {within} "
                      f"({100 * within / len(gaps):.1f} %)."] + _youla_flagged(problems)
    lines += ["", "## Speed against slycot (same problem, same run)", ""]
    lines += _speed_lines(problems, methods) or ["slycot not run."]
    lines += ["", "## Problems with a wrong, inaccurate, failed, unstable or timed-out "
              "result", ""] + _listing(problems, methods)
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("count", type=int, help="number of problems")
    ap.add_argument("seed", type=int, help="population seed")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--timeout", type=float, default=60.0,
                    help="time limit per method and problem, s (default 60)")
    ap.add_argument("--methods", default=",".join(METHODS),
                    help=f"comma-separated subset of {','.join(METHODS)}")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "STRESS.md"),
                    help="markdown report (default benchmarks/STRESS.md)")
    ap.add_argument("--raw", default=None, help="also write every result as JSON lines "
                    "(with --reclassify: the merged, re-judged results; .gz compresses)")
    ap.add_argument("--reclassify", default=None, metavar="RAW",
                    help="judge the results of an earlier --raw file again (no runs) and "
                         "write the report")
    ap.add_argument("--take", action="append", default=[], metavar="RAW:METHODS",
                    help="with --reclassify: the results of METHODS (comma-separated) "
                         "from the raw file RAW replace those of the same draws "
                         "(repeatable)")
    args = ap.parse_args(argv)
    methods = [m for m in args.methods.split(",") if m]
    unknown = set(methods) - set(METHODS)
    if unknown or args.count < 1 or args.jobs < 1 or not args.timeout > 0:
        ap.error(f"bad arguments (unknown methods: {sorted(unknown)})")
    if "slycot" in methods and not _installed("slycot"):
        methods.remove("slycot")
    if args.reclassify:
        return _reclassify(args, methods)
    return _campaign(args, methods)


def _read_raw(path: str) -> list[dict]:
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as fh:
        return [json.loads(line) for line in fh]


def _reclassify(args, methods) -> int:
    """The report of an earlier ``--raw`` file, every verdict computed again."""
    problems = _read_raw(args.reclassify)
    takes = [spec.rpartition(":")[::2] for spec in args.take]
    for (path, names), spec in zip(takes, args.take, strict=True):
        if not path or not names:
            raise SystemExit(f"--take {spec!r}: expected RAW:METHODS")
        newer = {pr["seed"]: pr["results"] for pr in _read_raw(path)}
        for pr in problems:
            for m in names.split(","):
                if m in newer.get(pr["seed"], {}):
                    pr["results"][m] = newer[pr["seed"]][m]
    for pr in problems:
        pr.update(classify(pr["results"], pr["lower"]))
    text = write_report(args, problems, methods, math.nan)
    taken = "".join(f"; {names} from {Path(path).name}" for path, names in takes)
    text = text.replace(" at commit ", f" (re-judged from {Path(args.reclassify).name}"
                        f"{taken}) at commit ", 1)
    Path(args.out).write_text(text)
    if args.raw:
        _write_raw(args.raw, problems)
    print(text)
    return 0


def _write_raw(path: str, problems: list[dict]) -> None:
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "wt") as fh:
        for pr in problems:
            fh.write(json.dumps(pr, default=float) + "\n")


def _campaign(args, methods) -> int:
    from lmi_gimc.population import draw_population

    t0 = time.monotonic()
    pop = draw_population(args.count, args.seed)
    results: dict[int, dict] = {p.seed: {} for p in pop}
    done = [0]
    total = 0

    def on_result(r):
        results[r["seed"]][r["method"]] = r
        done[0] += 1
        if done[0] % 50 == 0 or done[0] == total:
            print(f"{done[0]}/{total} results, {time.monotonic() - t0:.0f} s", flush=True)

    tasks = [(p.seed, m) for p in pop for m in methods if m != "slycot" or p.regular]
    total = len(tasks)
    pool = _Pool(args.jobs, args.timeout)
    try:
        pool.run(tasks, on_result)
    finally:
        pool.close()
    problems = []
    for p in pop:
        pr = {"seed": p.seed, "name": p.name, "features": p.features, "regular": p.regular,
              "states": p.plant.nstates, "results": results[p.seed]}
        pr.update(classify(results[p.seed], _lower_bound(p.seed)))
        problems.append(pr)
    text = write_report(args, problems, methods, time.monotonic() - t0)
    Path(args.out).write_text(text)
    if args.raw:
        _write_raw(args.raw, problems)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
