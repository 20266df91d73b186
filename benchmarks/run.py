"""Benchmarks of lmi_gimc against python-control/slycot and dkpy; markdown + RESULTS.md.

Measured in one run, on the same problems and the same machine:

1. End-to-end design time (median of ``--repeats`` runs after one warm-up run) of
   ``lmi_gimc.hinfsyn(..., method="lmi")`` and of the other methods, against
   python-control's ``hinfsyn``/``mixsyn`` (slycot SB10AD) and dkpy's LMI synthesis
   (``dkpy.HinfSynLmiBisection``), as ratios; the exact closed-loop H∞ norm that each
   tool's controller reaches (computed here with ``lmi_gimc.hinf_norm(lmi_gimc.lft(P, K))``,
   never taken from the tool) and its gap to the best γ_opt known.
2. The compile/solve split of the LMI method (``Design.info``).
3. Scaling with the number of states: random stable 2×2 plants with weights, generalized
   plants with n = 6 … 48 states; fitted exponent of time ∝ n^p.
4. Youla SOCP build + solve time against grid size and basis size.
5. Peak memory per method (fresh process per method).

Every measurement runs in a worker subprocess (``--worker``) so that a hanging or crashing
tool is killed after ``--timeout`` seconds without taking the benchmark down, and so that
memory is measured per process. Results go to stdout (markdown) and to ``--out``
(default ``benchmarks/RESULTS.md``).

Usage::

    python benchmarks/run.py [--quick] [--repeats 5] [--out benchmarks/RESULTS.md]
                             [--skip dkpy,slycot] [--timeout 900] [--sizes 6,12,24,48]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import importlib.util
import json
import math
import os
import platform
import selectors
import statistics
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
from importlib import metadata
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SEED_FILE = "problems/hydraulic_actuator.toml"
PREFIX = "@@CELL "  # marks the worker's result lines (libraries may print to stdout too)

#: Problems of the comparison table: key -> (label, file, parameter substitutions).
PROBLEMS: dict[str, tuple[str, str, dict[str, float]]] = {
    "seed_singular": ("seed, singular (GIMC open form, W2 empty)", SEED_FILE, {}),
    "seed_w2_0.1": ("seed, regular (W2 = 0.1)", SEED_FILE, {"W2.constant": 0.1}),
    "seed_w2_0.01": ("seed, regular (W2 = 0.01)", SEED_FILE, {"W2.constant": 0.01}),
    "sp_2_11": ("Skogestad–Postlethwaite ex. 2.11 (SISO S/KS)",
                "problems/sp_example_2_11_siso.toml", {}),
    "sp_3_8": ("Skogestad–Postlethwaite ex. 3.8 (2×2 S/KS)",
               "problems/sp_example_3_8_mimo.toml", {}),
}

#: Method key -> (label, tool it needs or None).
METHODS: dict[str, tuple[str, str | None]] = {
    "lmi": ("lmi_gimc lmi (default, backoff 1e-2)", None),
    "lmi_b3": ("lmi_gimc lmi (backoff 1e-3)", None),
    "riccati": ("lmi_gimc riccati", None),
    "riccati_reg": ("lmi_gimc riccati, regularised ε = 1e-4", None),
    "youla": ("lmi_gimc youla (default basis)", None),
    "slycot": ("control.hinfsyn (slycot SB10AD)", "slycot"),
    "mixsyn": ("control.mixsyn (slycot SB10AD)", "slycot"),
    "dkpy": ("dkpy.HinfSynLmiBisection (defaults)", "dkpy"),
    "dkpy_cmp": ("dkpy.HinfSynLmiBisection (settings comparable to lmi)", "dkpy"),
}

#: dkpy settings comparable to the lmi method's: the same solver options as lmi_gimc passes
#: to Clarabel (max_iter 400, Clarabel's default tolerances 1e-8), an LMI strictness of 10×
#: that tolerance, and a bisection resolving γ to 1e-6 relative (lmi: ~1e-7).
DKPY_COMPARABLE = {"bisection_atol": 1e-9, "bisection_rtol": 1e-6, "lmi_strictness": 1e-7,
                   "solver_params": {"solver": "CLARABEL", "max_iter": 400}}

# Random scaling plants: W1 = (s/M + wB)/(s + wB·A) (M = 1.5, wB = 1, A = 1e-3) on S,
# W2 = 0.1 on KS (regular problem), W3 = 10 (s + 2)/(s + 200) on T, each as w·I on a 2×2
# plant; n = n_G + 2 + 2 states.
SCALING_IO = 2
SCALING_WEIGHT_STATES = 4


# ========================================================================================
# worker side
# ========================================================================================
def _maxrss_mib() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def random_stable_plant(n_states: int, ny: int, nu: int, seed: int):
    """Random stable, strictly proper ny×nu plant with ``n_states`` states (fixed seed).

    Poles: real in [-10, -0.1] or complex pairs with real part in [-5, -0.1] and
    imaginary part in [0.5, 10], mixed by a random orthogonal similarity; B, C standard
    normal; D = 0.
    """
    import control as ct
    import numpy as np
    import scipy.linalg as sla

    rng = np.random.default_rng(seed)
    blocks, k = [], 0
    while k < n_states:
        if n_states - k >= 2 and rng.random() < 0.5:
            a, b = -rng.uniform(0.1, 5.0), rng.uniform(0.5, 10.0)
            blocks.append(np.array([[a, b], [-b, a]]))
            k += 2
        else:
            blocks.append(np.array([[-rng.uniform(0.1, 10.0)]]))
            k += 1
    Q, _ = np.linalg.qr(rng.standard_normal((n_states, n_states)))
    A = Q @ sla.block_diag(*blocks) @ Q.T
    B = rng.standard_normal((n_states, nu))
    C = rng.standard_normal((ny, n_states))
    return ct.ss(A, B, C, np.zeros((ny, nu)))


def scaling_weights():
    import control as ct

    W1 = ct.tf([1.0 / 1.5, 1.0], [1.0, 1e-3])
    W2 = ct.tf([0.1], [1.0])
    W3 = ct.tf([10.0, 20.0], [1.0, 200.0])
    return W1, W2, W3


_PROBLEM_CACHE: dict[str, Any] = {}


def build_problem(spec: dict[str, Any]):
    """``spec`` -> (P, nmeas, ncon, ctx) with ctx holding G and the weights (for mixsyn)."""
    key = json.dumps(spec, sort_keys=True)
    if key in _PROBLEM_CACHE:
        return _PROBLEM_CACHE[key]
    import lmi_gimc as lg

    if "random" in spec:
        n = int(spec["random"])
        G = random_stable_plant(n - SCALING_WEIGHT_STATES, SCALING_IO, SCALING_IO,
                                int(spec["seed"]))
        W1, W2, W3 = scaling_weights()
        P = lg.mixed_sensitivity_plant(G, W1, W2, W3)
        if P.nstates != n:
            raise RuntimeError(f"scaling plant has {P.nstates} states, expected {n}")
        out = (P, SCALING_IO, SCALING_IO,
               {"G": G, "W1": W1, "W2": W2, "W3": W3, "kind": "mixed_sensitivity"})
    else:
        pr = lg.load_problem(str(ROOT / spec["file"]))
        if spec.get("params"):
            pr = pr.with_params(dict(spec["params"]))
        P, ny, nu, kind = lg.problem_plant(pr)
        out = (P, ny, nu, {"G": pr.plant, "W1": pr.W1, "W2": pr.W2, "W3": pr.W3,
                           "kind": kind})
    _PROBLEM_CACHE[key] = out
    return out


def _design_info(d) -> dict[str, Any]:
    keys = ("compile_time", "solve_time", "verify_time", "synthesis_time", "n_sdp_solves",
            "backoff_achieved", "iterations", "solver", "grid_size", "n_theta")
    out = {k: d.info[k] for k in keys if k in d.info and _jsonable(d.info[k])}
    out["gamma_opt_accuracy"] = d.gamma_opt_accuracy
    return out


def _jsonable(x) -> bool:
    return isinstance(x, (int, float, str, bool)) or x is None


def make_call(method: str, P, ny: int, nu: int, ctx: dict[str, Any]):
    """A zero-argument callable running ``method`` once: returns (K, γ claimed, info)."""
    import lmi_gimc as lg

    def ours(name, **opts):
        def call():
            d = lg.hinfsyn(P, ny, nu, method=name, **opts)
            return d.controller, d.gamma_opt, _design_info(d)
        return call

    if method == "lmi":
        return ours("lmi")
    if method == "lmi_b3":
        return ours("lmi", backoff=1e-3)
    if method == "riccati":
        return ours("riccati")
    if method == "riccati_reg":
        return ours("riccati", regularize=1e-4)
    if method == "youla":
        return ours("youla")
    if method in ("slycot", "mixsyn"):
        import control as ct

        if lg.failed_assumptions(P, ny, nu, needed_by="riccati"):
            raise _NotApplicable("n/a (singular)")
        if method == "slycot":
            def call():
                K, _cl, gam, _rcond = ct.hinfsyn(P, ny, nu)
                return K, float(gam), {}
        else:
            if ctx["kind"] != "mixed_sensitivity":
                raise _NotApplicable("n/a (not a plain mixed-sensitivity problem)")

            def call():
                K, _cl, info = ct.mixsyn(ctx["G"], ctx["W1"], ctx["W2"], ctx["W3"])
                return K, float(info[0]), {}
        return call
    if method in ("dkpy", "dkpy_cmp"):
        import copy

        import cvxpy
        import dkpy

        def call():
            kw = copy.deepcopy(DKPY_COMPARABLE) if method == "dkpy_cmp" else {}
            # count the SDP solves that end in a solver failure (dkpy treats a failure as
            # "infeasible" and bisects upwards): wrap cvxpy.Problem.solve for this call
            failures = [0]
            original = cvxpy.Problem.solve

            def counted(self, *a, **k):
                try:
                    return original(self, *a, **k)
                except cvxpy.SolverError:
                    failures[0] += 1
                    raise

            cvxpy.Problem.solve = counted
            try:
                K, _N, gam, info = dkpy.HinfSynLmiBisection(**kw).synthesize(P, ny, nu)
            finally:
                cvxpy.Problem.solve = original
            if K is None:
                raise RuntimeError(f"dkpy returned no controller: {info.get('status')}")
            stats = info.get("solver_stats") or []
            solve = sum(float(s.solve_time or 0.0) for s in stats)
            return K, float(gam), {
                "solver": str(info["solver_params"].get("solver")),
                "iterations": int(info.get("iterations", 0)),
                "solve_time": solve,
                "lmi_strictness": float(info.get("lmi_strictness", float("nan"))),
                "solver_failures": failures[0],
            }
        return call
    raise ValueError(f"unknown method {method!r}")


class _NotApplicable(Exception):
    """The tool is not run on this problem (the cell says why)."""


def _short(err: BaseException) -> str:
    msg = str(err).strip().splitlines()[0] if str(err).strip() else ""
    return f"{type(err).__name__}: {msg[:150]}"


def run_synth_cell(cell: dict[str, Any]) -> dict[str, Any]:
    import lmi_gimc as lg

    P, ny, nu, ctx = build_problem(cell["problem"])
    out: dict[str, Any] = {"n": int(P.nstates)}
    try:
        call = make_call(cell["method"], P, ny, nu, ctx)
    except _NotApplicable as na:
        return {**out, "ok": False, "na": str(na)}
    memory = bool(cell.get("memory"))
    rss0 = _maxrss_mib()
    try:
        t0 = time.perf_counter()
        K, claim, info = call()
        cold = time.perf_counter() - t0
        rss1 = _maxrss_mib()
        times: list[float] = []
        infos: list[dict[str, Any]] = []
        budget = float(cell.get("budget", math.inf))
        if cold <= budget:
            t_start = time.perf_counter()
            for _ in range(int(cell.get("repeats", 5))):
                t0 = time.perf_counter()
                K, claim, info = call()
                times.append(time.perf_counter() - t0)
                infos.append(info)
                if time.perf_counter() - t_start > budget:
                    break
        tm_peak = None
        if cell.get("tracemalloc"):
            import tracemalloc

            tracemalloc.start()
            call()
            tm_peak = tracemalloc.get_traced_memory()[1] / 2**20
            tracemalloc.stop()
    except Exception as err:  # a failed tool is a result, not a crash of the benchmark
        return {**out, "ok": False, "error": _short(err)}
    cl = lg.lft(P, K)
    gamma = float(lg.hinf_norm(cl))
    stable = bool(lg.is_stable(cl))
    if stable and not math.isfinite(gamma):
        # hinf_norm and is_stable disagree (a stiff closed loop): keep the exact-norm
        # verdict, and record a frequency-grid lower bound and the eigenvalue spread
        import numpy as np

        w = np.logspace(-6, 12, 3001)
        F = lg.frequency_response(cl, w)
        out["grid_peak"] = float(np.max(np.linalg.norm(F, ord=2, axis=(1, 2))))
        lam = np.abs(np.linalg.eigvals(np.asarray(cl.A, dtype=float)))
        out["eig_range"] = [float(lam.min()), float(lam.max())]
    out.update(ok=True, cold=cold, times=times, gamma=gamma, stable=stable,
               claim=float(claim), order=int(getattr(K, "nstates", 0)),
               info=infos[len(infos) // 2] if infos else info)
    if infos:  # medians of the per-run split (same run count as the total)
        for key in ("compile_time", "solve_time", "verify_time"):
            vals = [i[key] for i in infos if isinstance(i.get(key), (int, float))]
            if vals:
                out["info"][key] = statistics.median(vals)
    if memory:
        out.update(rss_baseline=rss0, rss_peak=rss1, tracemalloc_peak=tm_peak)
    return out


def run_youla_cell(cell: dict[str, Any]) -> dict[str, Any]:
    from lmi_gimc.bases import Laguerre
    from lmi_gimc.synthesis.youla import default_grid, hinfsyn_youla

    P, ny, nu, _ctx = build_problem(cell["problem"])
    basis = Laguerre(50.0, int(cell["nbasis"]) - 1)  # + the constant = nbasis functions
    grid = default_grid(P, basis, int(cell["grid"]) - 2)  # + ω = 0 and ω = ∞
    builds, solves, walls, info = [], [], [], {}
    try:
        for i in range(int(cell.get("repeats", 5)) + 1):
            t0 = time.perf_counter()
            d = hinfsyn_youla(P, ny, nu, basis=basis, grid=grid, max_iter=1)
            wall = time.perf_counter() - t0
            info = d.info
            if i == 0:
                continue  # warm-up
            builds.append(d.info["compile_time"])
            solves.append(d.info["solve_time"])
            walls.append(wall)
    except Exception as err:
        return {"ok": False, "error": _short(err)}
    return {"ok": True, "build": statistics.median(builds), "solve": statistics.median(solves),
            "wall": statistics.median(walls), "runs": len(walls),
            "grid_size": info.get("grid_size"), "n_theta": info.get("n_theta"),
            "gamma": float(d.gamma)}


def worker_main() -> int:
    """Read a JSON list of cells from stdin; print one ``PREFIX`` JSON line per cell."""
    warnings.simplefilter("ignore")
    cells = json.loads(sys.stdin.read())
    import lmi_gimc  # noqa: F401  (import before the baseline memory reading)
    for name in ("cvxpy", "clarabel", "control", "slycot", "dkpy"):
        if importlib.util.find_spec(name) is not None:
            __import__(name)
    slow: set[str] = set()
    for cell in cells:
        group = cell.get("group")
        if group and group in slow:
            res = {"ok": False, "skipped": f"not run: a smaller size took > "
                                           f"{cell.get('size_limit')} s"}
        else:
            try:
                res = (run_youla_cell(cell) if cell.get("type") == "youla"
                       else run_synth_cell(cell))
            except Exception as err:
                res = {"ok": False, "error": _short(err),
                       "trace": traceback.format_exc(limit=3)}
            limit = cell.get("size_limit")
            if group and limit is not None and res.get("ok"):
                t = statistics.median(res["times"]) if res["times"] else res["cold"]
                if t > float(limit):
                    slow.add(group)
        res["id"] = cell["id"]
        sys.stdout.write(PREFIX + json.dumps(res) + "\n")
        sys.stdout.flush()
    return 0


# ========================================================================================
# driver side
# ========================================================================================
def run_cells(cells: list[dict[str, Any]], timeout: float, import_allowance: float = 60.0,
              log=None) -> dict[str, dict[str, Any]]:
    """Run ``cells`` in worker subprocesses; a cell over ``timeout`` s is killed and marked.

    After a timeout or a crash, a new worker continues with the remaining cells (cells of
    the same ``group`` after a timeout are marked as not run).
    """
    results: dict[str, dict[str, Any]] = {}
    pending = list(cells)
    while pending:
        errf = tempfile.TemporaryFile(mode="w+")
        proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--worker"],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=errf,
                                text=True, cwd=str(ROOT))
        assert proc.stdin is not None and proc.stdout is not None
        proc.stdin.write(json.dumps(pending))
        proc.stdin.close()
        sel = selectors.DefaultSelector()
        sel.register(proc.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + timeout + import_allowance
        current = pending[0]
        failure: dict[str, Any] | None = None
        while pending:
            left = deadline - time.monotonic()
            if left <= 0 or not sel.select(timeout=left):
                proc.kill()
                failure = {"ok": False, "timeout": timeout}
                break
            line = proc.stdout.readline()
            if not line:  # EOF: the worker died
                proc.wait()
                errf.seek(0)
                tail = [s for s in errf.read().strip().splitlines() if s.strip()][-1:]
                failure = {"ok": False, "error": f"worker exited with code {proc.returncode}"
                           + (f": {tail[0][:150]}" if tail else "")}
                break
            if not line.startswith(PREFIX):
                continue
            res = json.loads(line[len(PREFIX):])
            results[res["id"]] = res
            if log:
                log(current, res)
            pending.pop(0)
            if pending:
                current = pending[0]
            deadline = time.monotonic() + timeout
        sel.close()
        proc.wait()
        errf.close()
        if failure is not None and pending:
            failure["id"] = current["id"]
            results[current["id"]] = failure
            if log:
                log(current, failure)
            pending.pop(0)
            if "timeout" in failure and current.get("group"):
                group = current["group"]
                for c in [c for c in pending if c.get("group") == group]:
                    results[c["id"]] = {"ok": False, "id": c["id"],
                                        "skipped": "not run: a smaller size timed out"}
                    pending.remove(c)
    return results


# ---------------------------------------------------------------------------------------
# formatting helpers
# ---------------------------------------------------------------------------------------
def _exact_gamma(res: dict) -> float:
    """The exact norm a result reached (∞ for an unstable closed loop)."""
    return res["gamma"] if res["stable"] else math.inf


def _median_time(res: dict[str, Any]) -> float | None:
    if not res.get("ok"):
        return None
    return statistics.median(res["times"]) if res["times"] else res["cold"]


def _runs(res: dict[str, Any]) -> str:
    if not res.get("ok"):
        return ""
    return str(len(res["times"])) if res["times"] else "1 (cold)"


FAILURES: list[str] = []  # full messages of failed cells, listed under "Failures"


def _fail_text(res: dict[str, Any] | None, where: str = "") -> str:
    if res is None:
        return "not run"
    if "na" in res:
        return res["na"]
    if "skipped" in res:
        return res["skipped"]
    if "timeout" in res:
        return f"timeout (> {res['timeout']:g} s)"
    if "not_installed" in res:
        return "not installed"
    if "user_skip" in res:
        return "skipped (--skip)"
    msg = str(res.get("error", "?")).replace("|", "/")
    if not where:
        return f"failed: {msg}"
    entry = f"{where}: {msg}"
    if entry not in FAILURES:
        FAILURES.append(entry)
    return f"failed ({msg.split(':', 1)[0]}, failure {FAILURES.index(entry) + 1})"


def _f(x: float | None, spec: str = ".3f") -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def fit_exponent(ns: list[float], ts: list[float]) -> float | None:
    """Least-squares slope of log t against log n (None with fewer than two points)."""
    if len(ns) < 2:
        return None
    lx = [math.log(n) for n in ns]
    ly = [math.log(t) for t in ts]
    mx, my = statistics.fmean(lx), statistics.fmean(ly)
    sxx = sum((x - mx) ** 2 for x in lx)
    return sum((x - mx) * (y - my) for x, y in zip(lx, ly, strict=True)) / sxx


def _loadavg() -> tuple[float, float, float]:
    try:
        return os.getloadavg()
    except (AttributeError, OSError):
        return (float("nan"),) * 3


def machine_header(args, argv: list[str], load: tuple[float, float, float]) -> list[str]:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        cpu = platform.processor() or "unknown"
    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = os.cpu_count()
    versions = []
    for pkg in ("numpy", "scipy", "control", "slycot", "cvxpy", "clarabel", "dkpy"):
        try:
            versions.append(f"{pkg} {metadata.version(pkg)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{pkg} not installed")
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                                capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "lmi_gimc"],
                               cwd=ROOT, capture_output=True, text=True,
                               timeout=10).stdout.strip()
        commit = (commit or "unknown") + (" + uncommitted changes in lmi_gimc/" if dirty
                                          else " (lmi_gimc/ clean)")
    except (OSError, subprocess.SubprocessError):
        commit = "unknown"
    import hashlib

    digest = hashlib.sha256()
    for f in sorted((ROOT / "lmi_gimc").rglob("*.py")):
        digest.update(f.relative_to(ROOT).as_posix().encode() + b"\0" + f.read_bytes())
    return [
        "# lmi_gimc benchmarks", "",
        f"- date: {_dt.datetime.now().astimezone().isoformat(timespec='seconds')}",
        f"- CPU: {cpu}; {os.cpu_count()} logical cores ({affinity} usable)",
        f"- Python {platform.python_version()} ({platform.platform()})",
        f"- packages: {', '.join(versions)}",
        f"- lmi_gimc at git {commit}; sha256 of lmi_gimc/**/*.py as measured: "
        f"{digest.hexdigest()[:16]}",
        f"- load average at start (1/5/15 min): {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f}",
        f"- command: `{' '.join(['python benchmarks/run.py'] + argv)}`",
        f"- timing: `time.perf_counter` around the design call only; one warm-up run, then "
        f"the median of {args.repeats} runs (scaling cells: at most {min(args.repeats, 3)} "
        f"runs, no more once {args.budget:g} s are spent, none after a warm-up longer than "
        f"that; the run count is in each cell); every cell in a worker subprocess, killed "
        f"after "
        f"{args.timeout:g} s.",
        f"- BLAS/OpenMP threads in the workers: {args.blas_threads} "
        f"(OPENBLAS_NUM_THREADS, OMP_NUM_THREADS, MKL_NUM_THREADS; on a loaded 2-core "
        f"machine multi-threaded OpenBLAS oversubscribes the cores and made "
        f"control.hinfsyn 10–200× slower in our trials).",
        "",
    ]


# ---------------------------------------------------------------------------------------
# sections
# ---------------------------------------------------------------------------------------
def comparison_methods(problem_key: str) -> list[str]:
    ms = ["lmi", "lmi_b3"]
    if problem_key == "seed_singular":
        ms += ["riccati_reg", "youla", "slycot", "dkpy", "dkpy_cmp"]
    elif problem_key.startswith("seed"):
        ms += ["riccati", "youla", "slycot", "dkpy", "dkpy_cmp"]
    else:  # plain mixed sensitivity (no GIMC): the Youla method is not run, see notes
        ms += ["riccati", "mixsyn", "dkpy", "dkpy_cmp"]
    return ms


def comparison_section(prob_keys, results, problems_gamma) -> tuple[list[str], dict]:
    lines = ["## End-to-end design time and γ reached", "",
             "Time: median wall time of the whole design call (s). *× lmi*: that time over "
             "the default lmi time on the same problem (> 1: lmi is faster). *γ_opt "
             "claimed*: the tool's own estimate of the optimum (slycot/dkpy: the γ level "
             "they report). *γ reached*: the exact H∞ norm of lft(P, K) of the delivered "
             "controller, computed here with `lmi_gimc.hinf_norm` for every tool (∞ if "
             "unstable). *gap*: γ reached over the best γ_opt known, minus 1.", ""]
    headline: dict[str, dict[str, float]] = {}
    for pk in prob_keys:
        label = PROBLEMS[pk][0]
        rows = problems_gamma[pk]
        ref, ref_src = rows["ref"], rows["ref_source"]
        lines += [f"### {label}", "",
                  f"Best γ_opt known: {_f(ref, '.6f')} ({ref_src}).", "",
                  "| method | time (s) | runs | × lmi | γ_opt claimed | γ reached | gap | "
                  "order | notes |", "|---|---|---|---|---|---|---|---|---|"]
        t_lmi = _median_time(results.get(f"cmp:{pk}:lmi", {}))
        for m in comparison_methods(pk):
            res = results.get(f"cmp:{pk}:{m}")
            name = METHODS[m][0]
            if res is None or not res.get("ok"):
                lines.append(f"| {name} | {_fail_text(res, f'{label}, {name}')} | | | | | | | |")
                continue
            t = _median_time(res)
            ratio = t / t_lmi if t_lmi else None
            gam = _exact_gamma(res)
            gap = (gam / ref - 1.0) if ref and math.isfinite(gam) else None
            lines.append(
                f"| {name} | {_f(t)} | {_runs(res)} | {_f(ratio, '.2f')} | "
                f"{_f(res['claim'], '.6f')} | {_f(gam, '.6f')} | "
                f"{'—' if gap is None else f'{100 * gap:.3f} %'} | {res['order']} | "
                f"{_cell_notes(m, res)} |")
            if ratio is not None and m in ("slycot", "mixsyn", "dkpy", "dkpy_cmp"):
                headline.setdefault(m, {})[pk] = ratio
        lines.append("")
    return lines, headline


def _cell_notes(method: str, res: dict[str, Any]) -> str:
    info = res.get("info", {})
    notes = []
    if method.startswith("lmi"):
        want = 1e-3 if method == "lmi_b3" else 1e-2
        got = info.get("backoff_achieved")
        if isinstance(got, (int, float)) and abs(got - want) > 1e-6:
            notes.append(f"backoff achieved {got:.3g} (asked {want:g})")
        if "n_sdp_solves" in info:
            notes.append(f"{info['n_sdp_solves']} SDP solves")
    if method.startswith("dkpy"):
        notes.append(f"{info.get('iterations', '?')} SDP solves ({info.get('solver', '?')}), "
                     f"{info.get('solver_failures', '?')} of them failed (cvxpy SolverError)")
    if method == "youla" and "n_theta" in info:
        notes.append(f"{info['n_theta']} basis functions, {info.get('grid_size', '?')} "
                     "frequencies")
    if not res.get("stable", True):
        notes.append("closed loop UNSTABLE")
    if "grid_peak" in res:
        lo, hi = res["eig_range"]
        notes.append(f"closed loop stable (|eigenvalues| {lo:.2g} … {hi:.2g}) but "
                     f"lmi_gimc.hinf_norm returned inf; frequency-grid peak "
                     f"{res['grid_peak']:.6f} (a lower bound)")
    return "; ".join(notes)


def best_known(pk: str, results) -> tuple[float | None, str]:
    """Smallest γ_opt estimate (lmi, riccati, slycot/mixsyn) or exact γ reached by anyone."""
    cands = []
    for m in comparison_methods(pk):
        res = results.get(f"cmp:{pk}:{m}")
        if not res or not res.get("ok"):
            continue
        if m in ("lmi", "lmi_b3", "riccati", "slycot", "mixsyn"):
            cands.append((res["claim"], f"γ_opt of {METHODS[m][0]}"))
        if res["stable"]:
            cands.append((res["gamma"], f"exact γ reached by {METHODS[m][0]}"))
    if not cands:
        return None, "none"
    return min(cands, key=lambda c: c[0])  # ties: the first listed


def split_section(prob_keys, results) -> list[str]:
    lines = ["## LMI compile/solve split", "",
             "Medians over the timed runs of the default lmi design (Clarabel called "
             "directly: *compile* is the assembly of the conic data; with "
             "interface='cvxpy' it would be cvxpy's parameter substitution). *other*: "
             "total − compile − solve − verify (plant scaling, LMI data, controller "
             "reconstruction, the homotopy's own checks). The first (cold) call in a fresh "
             "process is in the memory table.",
             "", "| problem | total (s) | compile (s) | solve (s) | verify (s) | other (s) | "
                 "SDP solves |", "|---|---|---|---|---|---|---|"]
    for pk in prob_keys:
        res = results.get(f"cmp:{pk}:lmi")
        if not res or not res.get("ok"):
            where = f"{PROBLEMS[pk][0]}, {METHODS['lmi'][0]}"
            lines.append(f"| {PROBLEMS[pk][0]} | {_fail_text(res, where)} | | | | | |")
            continue
        t = _median_time(res)
        i = res["info"]
        c, s, v = (i.get(k) for k in ("compile_time", "solve_time", "verify_time"))
        other = t - (c or 0) - (s or 0) - (v or 0)
        lines.append(f"| {PROBLEMS[pk][0]} | {_f(t)} | {_f(c)} | {_f(s)} | {_f(v)} | "
                     f"{_f(other)} | {i.get('n_sdp_solves', '—')} |")
    lines.append("")
    return lines


SCALING_METHODS = ["lmi", "riccati", "slycot", "dkpy"]


def scaling_section(sizes, results, size_limit) -> tuple[list[str], dict[str, str]]:
    names = {"lmi": "lmi", "riccati": "riccati", "slycot": "control.hinfsyn",
             "dkpy": "dkpy LMI"}
    lines = ["## Scaling with the number of states", "",
             f"Random stable 2×2 plants G (seed = n, poles in the open left half-plane, "
             f"D = 0) with W1 = (s/1.5 + 1)/(s + 1e-3)·I, W2 = 0.1·I (regular), "
             f"W3 = 10 (s + 2)/(s + 200)·I: generalized plant with n = n_G + 4 states, "
             f"mixed sensitivity, 2 measurements, 2 controls. Each cell: median time (s) "
             f"[runs] and exact γ reached. A larger size is not run once a size took "
             f"> {size_limit:g} s (or timed out).", "",
             "| n | " + " | ".join(names[m] for m in SCALING_METHODS)
             + " | lmi compile / solve (s) |",
             "|---" * (len(SCALING_METHODS) + 2) + "|"]
    fits: dict[str, tuple[list[float], list[float]]] = {m: ([], []) for m in SCALING_METHODS}
    for n in sizes:
        cells = []
        for m in SCALING_METHODS:
            res = results.get(f"scale:{m}:{n}")
            if res is None or not res.get("ok"):
                cells.append(_fail_text(res, f"scaling n = {n}, {names[m]}"))
                continue
            t = _median_time(res)
            fits[m][0].append(n)
            fits[m][1].append(t)
            gam = _exact_gamma(res)
            cells.append(f"{_f(t)} [{_runs(res)}], γ {_f(gam, '.4f')}")
        res = results.get(f"scale:lmi:{n}") or {}
        split = "—"
        if res.get("ok"):
            i = res["info"]
            split = f"{_f(i.get('compile_time'))} / {_f(i.get('solve_time'))}"
        lines.append(f"| {n} | " + " | ".join(cells) + f" | {split} |")
    expo, exponents = [], {}
    for m in SCALING_METHODS:
        p = fit_exponent(*fits[m])
        expo.append("—" if p is None else f"**{p:.2f}** (n = {', '.join(map(str, fits[m][0]))})")
        if p is not None:
            exponents[names[m]] = f"{p:.2f} (n = {', '.join(map(str, fits[m][0]))})"
    lines.append("| fitted exponent p (time ∝ n^p) | " + " | ".join(expo) + " | |")
    lines += ["", "The exponent is the least-squares slope of log(time) against log(n) over "
              "the sizes that ran."]
    for m in SCALING_METHODS:
        ns, ts = fits[m]
        missing = [n for n in sizes if n not in ns and ns and n > ns[-1]]
        p = fit_exponent(ns, ts)
        if missing and p is not None:
            guess = ", ".join(f"n = {n}: ~{ts[-1] * (n / ns[-1]) ** p:.3g} s" for n in missing)
            lines.append(f"Extrapolated from the fit (not measured), {names[m]}: {guess}.")
    lines.append("")
    return lines, exponents


def youla_section(grids, bases, results) -> list[str]:
    lines = ["## Youla SOCP build + solve time", "",
             "Seed, regular (W2 = 0.1); one SOCP (`max_iter=1`: no grid refinement), "
             "Laguerre basis with pole 50 rad/s plus the constant term; grid from "
             "`default_grid` plus ω = 0 and ω = ∞. *build*: frequency responses and the "
             "conic data handed to Clarabel (`info['compile_time']`); *solve*: Clarabel "
             "(`info['solve_time']`); *whole call*: also the exact verification. Medians "
             "after one warm-up.", ""]
    for title, key, values, fixed in (
            ("grid size", "grid", grids, f"basis size {bases[len(bases) // 2]}"),
            ("basis size", "basis", bases, f"grid size {grids[len(grids) // 2]}")):
        lines += [f"Against {title} ({fixed}):", "",
                  f"| {title} | basis functions | build (s) | solve (s) | build + solve (s) | "
                  "whole call (s) | γ (exact) |", "|---|---|---|---|---|---|---|"]
        for v in values:
            res = results.get(f"youla:{key}:{v}")
            if res is None or not res.get("ok"):
                lines.append(f"| {v} | {_fail_text(res, f'youla {key} {v}')} | | | | | |")
                continue
            first = res["grid_size"] if key == "grid" else v
            lines.append(f"| {first} | {res['n_theta']} | {_f(res['build'])} | "
                         f"{_f(res['solve'])} | {_f(res['build'] + res['solve'])} | "
                         f"{_f(res['wall'])} | {_f(res['gamma'], '.5f')} |")
        lines.append("")
    return lines


def memory_section(mem_problems, mem_methods, results) -> list[str]:
    lines = ["## Peak memory", "",
             "One fresh worker process per method and problem; everything (numpy, scipy, "
             "control, cvxpy, clarabel, slycot, dkpy) is imported before the baseline is "
             "read. *peak RSS*: `getrusage(RUSAGE_SELF).ru_maxrss` after the first design "
             "call (the real process peak, native solver memory included); *Δ RSS*: over "
             "the baseline after imports (includes lazily loaded modules and solver "
             "libraries, 0 when the call stays below the import high-water mark); "
             "*tracemalloc peak*: Python-level allocations (numpy arrays included, native "
             "solver memory excluded) during a second call. *first call*: the time of that "
             "first (cold) call (for dkpy, cvxpy's canonicalisation included).", "",
             "| problem | method | first call (s) | peak RSS (MiB) | Δ RSS (MiB) | "
             "tracemalloc peak (MiB) |", "|---|---|---|---|---|---|"]
    for pk, plabel in mem_problems:
        for m in mem_methods:
            if pk == "rand12" and m == "youla":
                continue  # Youla is for stable GIMC Q-design plants (see the notes)
            res = results.get(f"mem:{pk}:{m}")
            if res is None or not res.get("ok"):
                lines.append(f"| {plabel} | {METHODS[m][0]} | "
                             f"{_fail_text(res, f'memory, {plabel}, {METHODS[m][0]}')} | | | |")
                continue
            lines.append(
                f"| {plabel} | {METHODS[m][0]} | {_f(res['cold'])} | "
                f"{_f(res['rss_peak'], '.1f')} | "
                f"{_f(res['rss_peak'] - res['rss_baseline'], '.1f')} | "
                f"{_f(res.get('tracemalloc_peak'), '.1f')} |")
    lines.append("")
    return lines


def summary_section(headline, results, prob_keys, exponents) -> list[str]:
    lines = ["## Summary", ""]
    for m, what in (("dkpy", "dkpy LMI (HinfSynLmiBisection, defaults)"),
                    ("dkpy_cmp", "dkpy LMI (comparable settings)"),
                    ("slycot", "control.hinfsyn (slycot)"), ("mixsyn", "control.mixsyn (slycot)")):
        if m not in headline:
            continue
        rs = headline[m]
        parts = [f"{PROBLEMS[pk][0]} {r:.2f}×" for pk, r in rs.items()]
        lines.append(f"- **time of {what} / time of lmi**: " + "; ".join(parts)
                     + f" (range {min(rs.values()):.2f}–{max(rs.values()):.2f}×).")
    for m in ("lmi", "lmi_b3", "dkpy", "dkpy_cmp", "slycot", "mixsyn"):
        gaps = []
        for pk in prob_keys:
            res = results.get(f"cmp:{pk}:{m}")
            ref = results.get(f"ref:{pk}")
            if res and res.get("ok") and res["stable"] and ref:
                g = res["gamma"]
                gaps.append(f"{PROBLEMS[pk][0]} " + (f"{100 * (g / ref - 1):.3f} %"
                                                     if math.isfinite(g) else "— (norm inf)"))
        if gaps:
            lines.append(f"- gap of the exact γ reached to the best γ_opt known, "
                         f"{METHODS[m][0]}: " + "; ".join(gaps) + ".")
    if "dkpy" in headline:
        rs = headline["dkpy"]
        closer = []
        both = []  # ≥ 10× faster and a lower exact γ, by the default lmi or backoff 1e-3
        for pk in rs:
            b = results.get(f"cmp:{pk}:dkpy", {})
            if not b.get("ok"):
                continue
            gb, tb = _exact_gamma(b), _median_time(b)
            a = results.get(f"cmp:{pk}:lmi", {})
            if a.get("ok"):
                closer.append(_exact_gamma(a) < gb)
            # (the backoff is the user's trade between the gap and the conditioning)
            met = [m for m in ("lmi", "lmi_b3")
                   if (a := results.get(f"cmp:{pk}:{m}", {})).get("ok")
                   and _exact_gamma(a) < gb and tb >= 10.0 * _median_time(a)]
            both.append(f"{PROBLEMS[pk][0]}: " + (" and ".join(METHODS[m][0] for m in met)
                                                  if met else "neither"))
        fast = sum(r >= 10.0 for r in rs.values())
        lines.append(f"- target \"≥ 10× faster than dkpy's LMI\": met on {fast} of {len(rs)} "
                     f"problems; \"closer to the optimum\" (exact γ reached by the default lmi "
                     f"below dkpy's): {sum(closer)} of {len(closer)}.")
        lines.append("- both (≥ 10× faster than dkpy's defaults *and* a lower exact γ) by: "
                     + "; ".join(both) + ".")
    if exponents:
        lines.append("- fitted growth exponent of the design time (time ∝ n^p): "
                     + "; ".join(f"{k} p = {v}" for k, v in exponents.items()) + ".")
    lines.append("")
    return lines


def failures_section() -> list[str]:
    if not FAILURES:
        return []
    return ["## Failures", ""] + [f"{i}. {msg}" for i, msg in enumerate(FAILURES, 1)] + [""]


def notes_section(args) -> list[str]:
    return [
        "## Settings and notes", "",
        "- lmi: `hinfsyn(P, nmeas, ncon, method=\"lmi\")` with its defaults (CLARABEL, "
        "controller at (1 + backoff)·γ_opt with backoff 1e-2, rescaling passes to "
        "pass_rtol 1e-6, Clarabel called directly on the conic data), and once more with "
        "backoff 1e-3. Its time includes its own exact "
        "verification of the controller (`verify_time`); the other tools' times do not "
        "include the verification done here.",
        "- riccati: Glover–Doyle γ-bisection to gtol 1e-6, central controller at "
        "(1 + 1e-2)·γ_opt; on the singular seed it designs for the ε = 1e-4 regularised "
        "plant and is verified on the original one.",
        "- youla: default basis and grid with exact-norm grid refinement (tol 1e-3); run on "
        "the GIMC problems only (its design domain: stable Q-design plants; on the "
        "plain mixed-sensitivity problems its default basis is far from the optimum and the "
        "2×2 case takes minutes).",
        "- control.hinfsyn / control.mixsyn: slycot SB10AD γ-iteration with python-control's "
        "defaults; never run on the singular problem (D12 = 0: SB10AD refuses or hangs), "
        "shown as n/a (singular).",
        "- dkpy: `dkpy.HinfSynLmiBisection()` with its defaults — cvxpy with CLARABEL "
        "(tol_gap_abs = tol_gap_rel = tol_feas = tol_infeas_abs = tol_infeas_rel = 1e-9), "
        "LMI strictness 1e-8 (10 × the solver tolerance), bisection from 0 to an initial "
        "guess of 10 (doubled until feasible) with atol 1e-5 and rtol 1e-4, at most 100 "
        "iterations; the controller is the one of the last feasible bisection level. Its "
        "bisection tolerance (1e-4 relative) is looser than the lmi method's γ_opt accuracy "
        "(~1e-7), which favours dkpy's time. *Comparable settings*: "
        f"`HinfSynLmiBisection(**{DKPY_COMPARABLE})` — the solver options lmi_gimc gives "
        "Clarabel (max_iter 400, Clarabel's default tolerances 1e-8), strictness 10× that, "
        "γ resolved to 1e-6 relative.",
        "- dkpy counts an SDP solve that fails (cvxpy SolverError, \"Solver 'CLARABEL' "
        "failed\") as infeasible and bisects upwards; the notes column gives how many of its "
        "solves failed in the timed run. Where most fail, at levels far above the optimum, "
        "its bisection ends far above γ_opt and so does the γ its controller reaches.",
        "- All tools get the same generalized plant P (the realisation lmi_gimc builds from "
        "the problem file); dkpy works on it unscaled, lmi and Riccati balance it "
        "internally.",
        "- Best γ_opt known: the smallest of the γ_opt estimates of lmi, Riccati and slycot "
        "and of the exact norms reached by any controller in the table (an exact norm of a "
        "stabilising controller is an upper bound of the infimum).",
        "- Times were measured on a shared machine; the load average at start and end is in "
        "the header and the footer.",
        "",
    ]


# ---------------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["--worker"]:
        return worker_main()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="tiny sizes (smoke test): one problem, 1 repeat, n = 6 only")
    ap.add_argument("--repeats", type=int, default=None, help="timed runs per cell (5)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "RESULTS.md"),
                    help="markdown file to write (default benchmarks/RESULTS.md)")
    ap.add_argument("--skip", default="",
                    help="comma list of tools/sections to skip: dkpy, slycot, youla, "
                         "scaling, memory")
    ap.add_argument("--timeout", type=float, default=None,
                    help="seconds before a cell's worker is killed (900; quick 60)")
    ap.add_argument("--sizes", default=None, help="scaling sizes n (default 6,12,24,48)")
    ap.add_argument("--size-limit", type=float, default=60.0,
                    help="do not run a larger n after a run took longer than this (s)")
    ap.add_argument("--budget", type=float, default=20.0,
                    help="scaling cells stop repeating after this many seconds")
    ap.add_argument("--blas-threads", type=int, default=1,
                    help="BLAS/OpenMP threads in the worker processes (default 1)")
    args = ap.parse_args(argv)
    quick = args.quick
    if args.repeats is None:
        args.repeats = 1 if quick else 5
    if args.timeout is None:
        # the LMI design at n = 48 takes ~5 min (measured 308 s): a cell is killed only
        # well beyond that
        args.timeout = 60.0 if quick else 900.0
    skip = {s.strip().lower() for s in args.skip.split(",") if s.strip()}
    sizes = ([6] if quick else [6, 12, 24, 48]) if args.sizes is None else \
        [int(s) for s in args.sizes.split(",")]
    installed = {t: importlib.util.find_spec(t) is not None for t in ("slycot", "dkpy")}
    t_begin = time.perf_counter()
    load_start = _loadavg()
    header = machine_header(args, argv, load_start)  # source hash of the code measured
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(args.blas_threads)  # inherited by the workers

    def unavailable(m: str) -> dict[str, Any] | None:
        tool = METHODS[m][1] or ("youla" if m == "youla" else None)
        if tool in skip:
            return {"ok": False, "user_skip": True}
        if tool in installed and not installed[tool]:
            return {"ok": False, "not_installed": True}
        return None

    def log(cell, res):
        status = "ok" if res.get("ok") else _fail_text(res)
        t = _median_time(res) if res.get("ok") and "times" in res else None
        print(f"[{time.perf_counter() - t_begin:7.1f} s] {cell['id']}: {status}"
              + (f" ({t:.3f} s)" if t is not None else ""), file=sys.stderr, flush=True)

    prob_keys = ["seed_w2_0.1"] if quick else list(PROBLEMS)
    cells: list[dict[str, Any]] = []
    results: dict[str, dict[str, Any]] = {}

    def add(cell_id: str, method: str | None, cell: dict[str, Any]) -> None:
        bad = unavailable(method) if method else None
        if bad is not None:
            results[cell_id] = bad
        else:
            cells.append({"id": cell_id, **cell})

    for pk in prob_keys:
        _label, file, params = PROBLEMS[pk]
        for m in comparison_methods(pk):
            add(f"cmp:{pk}:{m}", m, {"problem": {"file": file, "params": params},
                                     "method": m, "repeats": args.repeats})
    if "scaling" not in skip:
        for m in SCALING_METHODS:
            for n in sizes:
                add(f"scale:{m}:{n}", m, {
                    "problem": {"random": n, "seed": n}, "method": m,
                    "repeats": min(args.repeats, 3), "budget": args.budget,
                    "group": f"scale:{m}", "size_limit": args.size_limit})
    grids = [100] if quick else [100, 300, 1000, 3000]
    bases = [10] if quick else [10, 20, 30, 40]
    if "youla" not in skip:
        seed_reg = {"file": SEED_FILE, "params": {"W2.constant": 0.1}}
        mid_b, mid_g = bases[len(bases) // 2], grids[len(grids) // 2]
        for g in grids:
            cells.append({"id": f"youla:grid:{g}", "type": "youla", "problem": seed_reg,
                          "grid": g, "nbasis": mid_b, "repeats": args.repeats})
        for b in bases:
            cells.append({"id": f"youla:basis:{b}", "type": "youla", "problem": seed_reg,
                          "grid": mid_g, "nbasis": b, "repeats": args.repeats})
    results.update(run_cells(cells, args.timeout, log=log))

    # memory: a fresh process per (problem, method)
    mem_problems = [("seed_w2_0.1", PROBLEMS["seed_w2_0.1"][0])]
    mem_methods = ["lmi"] if quick else ["lmi", "riccati", "youla", "slycot", "dkpy"]
    if not quick:
        mem_problems.append(("rand12", "random plant, n = 12 (scaling family)"))
    if "memory" not in skip:
        for pk, _ in mem_problems:
            spec = ({"random": 12, "seed": 12} if pk == "rand12" else
                    {"file": PROBLEMS[pk][1], "params": PROBLEMS[pk][2]})
            for m in mem_methods:
                if pk == "rand12" and m == "youla":
                    continue
                cid = f"mem:{pk}:{m}"
                bad = unavailable(m)
                if bad is not None:
                    results[cid] = bad
                    continue
                results.update(run_cells([{"id": cid, "problem": spec, "method": m,
                                           "repeats": 0, "memory": True,
                                           "tracemalloc": True}], args.timeout, log=log))

    problems_gamma = {}
    for pk in prob_keys:
        ref, src = best_known(pk, results)
        problems_gamma[pk] = {"ref": ref, "ref_source": src}
        results[f"ref:{pk}"] = ref
    cmp_lines, headline = comparison_section(prob_keys, results, problems_gamma)
    body = cmp_lines + split_section(prob_keys, results)
    exponents: dict[str, str] = {}
    if "scaling" in skip:
        body += ["## Scaling with the number of states", "", "skipped (--skip scaling)", ""]
    else:
        sc_lines, exponents = scaling_section(sizes, results, args.size_limit)
        body += sc_lines
    if "youla" in skip:
        body += ["## Youla SOCP build + solve time", "", "skipped (--skip youla)", ""]
    else:
        body += youla_section(grids, bases, results)
    if "memory" in skip:
        body += ["## Peak memory", "", "skipped (--skip memory)", ""]
    else:
        body += memory_section(mem_problems, mem_methods, results)
    out = list(header)
    out += summary_section(headline, results, prob_keys, exponents)
    out += body + failures_section() + notes_section(args)
    load = _loadavg()
    out += [f"Total benchmark wall time: {time.perf_counter() - t_begin:.0f} s; load average "
            f"at the end: {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f}.", ""]
    text = "\n".join(out)
    print(text)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
