"""Benchmark of the Youla-parameter method (lmi_gimc.synthesis.youla); markdown to stdout.

1. Defaults on every problem file and on the unstable / non-minimum-phase examples: exact
   norm of the delivered design against the LMI method's γ_opt (the comparison, made
   here, not inside the Youla method), the sound pointwise lower bound, basis, time.
2. Gap and time against basis size and basis kind: the automatic generalised orthonormal
   basis (GOBF) at each growth step, and Laguerre bases of doubling order at the
   automatic pole, each solved as a given basis.

Every γ is the exact H∞ norm of the verified closed loop (never a grid value). Times are
wall-clock seconds of the whole call (verification included) with single-threaded BLAS,
on a shared machine: compare within one run.

Usage::

    python benchmarks/youla_bench.py [--quick] [--out benchmarks/YOULA.md]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import control as ct  # noqa: E402
import numpy as np  # noqa: E402

import lmi_gimc as lg  # noqa: E402
from lmi_gimc.bases import Laguerre, pole_magnitudes  # noqa: E402
from lmi_gimc.synthesis.youla import (  # noqa: E402
    basis_sequence,
    hinfsyn_youla,
    parametrize,
    problem_poles,
)


def _weight(wb, M=1.5, A=1e-3):
    return ct.tf([1 / M, wb], [1.0, wb * A])


def cases():
    """(label, P, nmeas, ncon) of the problem files and the unstable / NMP examples."""
    out = []
    for f in sorted((ROOT / "problems").glob("*.toml")):
        P, nm, nc, _ = lg.problem_plant(lg.load_problem(f))
        out.append((f.stem, P, nm, nc))
    G = ct.tf([1.0, -2.0], np.polymul([1.0, -0.5], [0.2, 1.0]))
    out.append(("(s−2)/((s−0.5)(0.2s+1)), S/KS",
                lg.mixed_sensitivity_plant(G, _weight(0.1), ct.tf([0.2], [1.0])), 1, 1))
    A = np.diag([1.0, -2.0, -3.0])
    B = np.array([[1.0, 0.3], [0.5, 1.0], [0.2, 0.7]])
    C = np.array([[1.0, 0.0, 1.0], [0.4, 1.0, 0.0]])
    G2 = lg.systems.statespace(A, B, C, np.zeros((2, 2)))
    W1 = ct.append(ct.ss(_weight(0.5)), ct.ss(_weight(0.5)))
    out.append(("2×2, unstable pole at s = 1, S/KS",
                lg.mixed_sensitivity_plant(G2, W1, ct.tf([0.1], [1.0])), 2, 2))
    return out


def _timed(func, *args, **kwargs):
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        out = func(*args, **kwargs)
    return out, time.perf_counter() - t0


def defaults_table(items, refs) -> list[str]:
    lines = ["## Defaults: every problem file and the unstable / NMP examples", "",
             "| problem | states | LMI γ_opt | Youla exact γ | gap | lower bound (all K) "
             "| grid bound (this basis) | basis (functions) | stop | time (s) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for label, P, nm, nc in items:
        d, t = _timed(hinfsyn_youla, P, nm, nc)
        ref = refs[label]
        search = d.info["basis_search"]
        stop = "size limit" if "size" in search.stop_reason else "improvement < basis_tol"
        lines.append(
            f"| {label} | {P.nstates} | {ref:.6g} | {d.gamma:.6g} | {d.gamma / ref - 1:+.3%} "
            f"| {d.info['lower_bound']:.4g} | {d.gamma_opt:.6g} | {search.kind} "
            f"{search.sizes} | {stop} | {t:.2f} |")
    lines += ["", "*gap*: exact norm over the LMI γ_opt − 1. *lower bound*: the pointwise "
              "(Parrott) bound, sound over all stabilising controllers. *grid bound*: the "
              "SOCP optimum, a lower bound over the delivered basis only. Basis: sizes of "
              "the growth steps (the best step is delivered).", ""]
    return lines


def _bases_by_kind(P, nm, nc, steps: int):
    """(kind, basis) pairs: GOBF growth steps and Laguerre orders at the automatic pole."""
    param = parametrize(P, nm, nc)
    dt = 0.0 if lg.systems.is_continuous(P) else float(P.dt)
    gen = basis_sequence("gobf", param, P)
    out = [("gobf", next(gen)) for _ in range(steps)]
    mags = pole_magnitudes(problem_poles(param, P), dt)
    mags = mags[np.isfinite(mags) & (mags > 0)]
    a = math.sqrt(mags.min() * mags.max())
    out += [("laguerre", Laguerre(a, n)) for n in (4, 8, 16, 32)[:steps]]
    return out


def sweep_table(items, refs, steps: int) -> list[str]:
    lines = ["## Gap and time against basis size and kind", "",
             "| problem | kind | functions | exact γ | gap | time (s) |",
             "|---|---|---|---|---|---|"]
    for label, P, nm, nc in items:
        for kind, basis in _bases_by_kind(P, nm, nc, steps):
            try:
                d, t = _timed(hinfsyn_youla, P, nm, nc, basis=basis)
                gap = f"{d.gamma / refs[label] - 1:+.3%}"
                gam = f"{d.gamma:.6g}"
            except lg.LmiGimcError as err:
                gap, gam, t = f"failed: {type(err).__name__}", "—", math.nan
            lines.append(f"| {label} | {kind} | {basis.n_functions} | {gam} | {gap} | "
                         f"{t:.2f} |")
    lines += ["", "*gobf*: the automatic basis at growth steps 0, 1, 2, … (the problem's "
              "pole set k + 1 times and k extension poles); *laguerre*: one real pole at "
              "the geometric mean of the problem's pole magnitudes. Each row is one design "
              "with that basis given (grid refinement to tol = 1e-3).", ""]
    return lines


def _commit() -> str:
    import subprocess

    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                              capture_output=True, text=True).stdout.strip() or "?"
    except OSError:
        return "?"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two basis sizes per kind")
    ap.add_argument("--out", help="also write the markdown to this file")
    args = ap.parse_args(argv)
    items = cases()
    refs = {}
    for label, P, nm, nc in items:
        d, _ = _timed(lg.hinfsyn, P, nm, nc, method="lmi")
        refs[label] = d.gamma_opt
    out = ["# Youla-parameter method benchmark", "",
           f"`python benchmarks/youla_bench.py{' --quick' if args.quick else ''}` at commit "
           f"{_commit()}; numpy {np.__version__}, control {ct.__version__}.", ""]
    out += defaults_table(items, refs)
    out += sweep_table(items, refs, 2 if args.quick else 4)
    text = "\n".join(out) + "\n"
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
