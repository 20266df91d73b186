"""One hand-written cvxpy + Clarabel γ-minimisation of the Gahinet–Apkarian LMIs, against
the whole LMI design, on the scaling plants of run.py.

    OPENBLAS_NUM_THREADS=1 python benchmarks/lmi_bare.py 12 20 24 32 48

The bare program is what a user would write from the textbook: variables R, S, γ; the
R- and S-LMIs projected on the null spaces of ``[B2ᵀ D12ᵀ]`` and ``[C2 D21]``, the
coupling ``[[R, I], [I, S]] ⪰ 0``, non-strict, minimise γ; no scaling, no controller, no
verification. Its time is cvxpy's canonicalisation plus Clarabel's solve (both reported).
The design column is ``lg.hinfsyn(P, ny, nu, method="lmi")`` with its defaults (γ_opt,
certified bracket, controller, exact verification). γ errors are against the Riccati
γ_opt.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sla

sys.path.insert(0, str(Path(__file__).resolve().parent))

from run import build_problem  # noqa: E402

import lmi_gimc as lg  # noqa: E402


def bare_gamma(P, ny: int, nu: int) -> tuple[float, float, float, str]:
    """(γ, canonicalisation time, solve time, status) of the textbook program."""
    import cvxpy as cp

    b = lg.partition(P, ny, nu)
    n = b.A.shape[0]
    NR = sla.null_space(np.hstack([b.B2.T, b.D12.T]))
    NS = sla.null_space(np.hstack([b.C2, b.D21]))
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    nz, nw = b.C1.shape[0], b.B1.shape[1]
    MR = cp.bmat([[b.A @ R + R @ b.A.T, R @ b.C1.T, b.B1],
                  [b.C1 @ R, -g * np.eye(nz), b.D11],
                  [b.B1.T, b.D11.T, -g * np.eye(nw)]])
    MS = cp.bmat([[b.A.T @ S + S @ b.A, S @ b.B1, b.C1.T],
                  [b.B1.T @ S, -g * np.eye(nw), b.D11.T],
                  [b.C1, b.D11, -g * np.eye(nz)]])
    TR = sla.block_diag(NR, np.eye(nw))
    TS = sla.block_diag(NS, np.eye(nz))
    LR, LS = TR.T @ MR @ TR, TS.T @ MS @ TS
    cons = [(LR + LR.T) / 2 << 0, (LS + LS.T) / 2 << 0,
            cp.bmat([[R, np.eye(n)], [np.eye(n), S]]) >> 0]
    prob = cp.Problem(cp.Minimize(g), cons)
    t0 = time.perf_counter()
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError:  # no solver_stats: the whole time is reported as solve
        return float("nan"), 0.0, time.perf_counter() - t0, "Clarabel failed"
    total = time.perf_counter() - t0
    solve = float(prob.solver_stats.solve_time or total)
    gam = float("nan") if g.value is None else float(g.value)
    return gam, total - solve, solve, prob.status


def main(argv) -> int:
    sizes = [int(a) for a in argv] or [12, 20, 24]
    print("| n | bare cvxpy + Clarabel: canonicalise / solve (s) | bare γ error | LMI design "
          "(s) | interface | design γ_opt error | design stated accuracy | Riccati (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for n in sizes:
        P, ny, nu, _ = build_problem({"random": n, "seed": n})
        t0 = time.perf_counter()
        r = lg.hinfsyn(P, ny, nu, method="riccati")
        t_ric = time.perf_counter() - t0
        gam, t_can, t_sol, status = bare_gamma(P, ny, nu)
        t0 = time.perf_counter()
        d = lg.hinfsyn(P, ny, nu, method="lmi")
        t_lmi = time.perf_counter() - t0
        ref = r.gamma_opt
        print(f"| {n} | {t_can:.2f} / {t_sol:.2f} ({status}) | {abs(gam - ref) / ref:.1e} | "
              f"{t_lmi:.2f} | {d.info['interface']} | {abs(d.gamma_opt - ref) / ref:.1e} | "
              f"{d.gamma_opt_accuracy / d.gamma_opt:.1e} | {t_ric:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
