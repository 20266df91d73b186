"""H∞ synthesis by bounded-real-lemma LMIs in elimination form (cvxpy, Clarabel by default).

Method
------
For a generalized plant (conventions in :mod:`lmi_gimc.systems`)

    ẋ = A x + B1 w + B2 u,   z = C1 x + D11 w + D12 u,   y = C2 x + D21 w + D22 u

(``x[k+1]`` in discrete time) there is a stabilising controller with
``‖lft(P, K)‖∞ < γ`` iff there are symmetric ``R, S`` with (Gahinet & Apkarian 1994,
Thms 4.3 and 5.3; Iwasaki & Skelton 1994)

    N12ᵀ M_R(R, γ) N12 ≺ 0,    N21ᵀ M_S(S, γ) N21 ≺ 0,    [[R, I], [I, S]] ⪰ 0,

``N12 = blkdiag(null [B2ᵀ D12ᵀ], I)``, ``N21 = blkdiag(null [C2 D21], I)`` and, in
continuous time, ``M_R = [[A R + R Aᵀ, R C1ᵀ, B1], [C1 R, −γI, D11], [B1ᵀ, D11ᵀ, −γI]]``,
``M_S = [[Aᵀ S + S A, S B1, C1ᵀ], [B1ᵀ S, −γI, D11ᵀ], [C1, D11, −γI]]``; in discrete time
``A R + R Aᵀ → A R Aᵀ − R`` with ``C1 R C1ᵀ`` added to the ``(z, z)`` block (dually for S).
The LMIs are linear in γ; ``γ_opt`` is their infimum. ``D22`` does not enter: the
controller is designed for ``D22 = 0`` and mapped back by ``K = K̃ (I + D22 K̃)^{-1}``
(positive feedback ``u = K y``: with ``ỹ = y − D22 u`` the loop ``u = K̃ ỹ`` is that K).

γ_opt: the limit form and rescaling passes (accuracy)
------------------------------------------------------
The infimum is very often not attained by finite ``(R, S)`` and a plain interior-point
solve then stops far from it (seed problem, ``W2 = 0.1``: 2.4e-4 relative error; singular
seed: 4e-2). Three devices give the infimum to ~1e-7 instead:

1. *Free blocks, recursively* (singular problems, ``D12``/``D21`` rank deficient). Each
   projected LMI has the form ``Ψ(γ) + sym(Kᵀ X N)``; the block of X outside the range of
   ``N`` does not enter and goes to infinity in the limit, and the free off-diagonal block
   is removed by the elimination lemma, which leaves an LMI of the same form in the
   remaining block plus a variable-free LMI. Repeating this follows the infinite-zero
   structure (three levels for the seed problem: ``G_N`` has relative degree 3). The
   coupling becomes ``[[R_u, U_Rᵀ U_S], [U_Sᵀ U_R, S_u]] ⪰ 0`` on the remaining blocks.
2. *Variables at infinity on stable modes*: ``D21`` square and invertible (every
   ``augw`` plant, ``y = w − G u``, and every GIMC Q-design plant, where ``y = d``) lets
   ``S → ∞`` on the stable invariant subspace of ``Ã = A − B1 D21⁻¹ C2``; the S-LMI keeps
   ``S_u = Uᵀ S U`` on the other modes (U orthonormal, from an ordered Schur form) and the
   coupling becomes ``[[R, U], [Uᵀ, S_u]] ⪰ 0``. With ``Ã`` stable (disturbance
   feedforward) S disappears and only the R-LMI and ``R_u ⪰ 0`` remain. ``D12`` square
   (output estimation) is the dual (``R → ∞``).
3. *Rescaling passes*: the first pass is solved on equilibrated data (diagonal
   power-of-two scalings of the variables and of the block rows, symmetric Ruiz
   iterations); after each solve the variables are rescaled by a congruence with the
   square root of the solution and each block by the inverse square root of its slack
   (``_expand_factor``), and the problem is solved again; the passes stop when γ changes
   by less than ``pass_rtol`` relative (default 1e-6) or lies that close above the
   certified lower bound. A pass Clarabel does not finish is retried with other settings.

These LMIs are solved non-strictly (margin 0: ``γ_opt`` is an infimum, and a margin as
small as ``1e-9·‖data‖`` moved it by 1e-3 on a discretised seed problem).
``gamma_opt_accuracy`` comes from certified bounds wherever they are obtained: below,
weak duality with the pass's duals moved exactly onto the dual constraints (positive
semidefinite by construction, checked); above, a point whose blocks are positive definite
beyond the rounding allowance (checked by their eigenvalues on the equilibrated data, an
exact transform of the original ones). γ_opt is a pass's γ clipped into the bracket and
the accuracy its distance to the farther bound (at least ``max(pass_rtol, 1e-6)·γ_opt``).
A pass below a certified lower bound is discarded; a wide bracket triggers a second run
(variables rescaled only) and, for γ far from 1, a γ stage with z rescaled. Without both
bounds the passes' agreement is used, widened to the bound there is and to the delivered
controller's exact norm. ``info["gamma_certified"]`` and ``info["gamma_bounds"]`` say
which. docs/lmi.md gives the measurements.

Discrete time
-------------
By default (``discrete_route="bilinear"``) a discrete plant is designed on its Tustin
continuous equivalent (:mod:`lmi_gimc.bilinear`, ``α = 2/dt``: the same closed-loop H∞
norms) and the controller mapped back and verified on the discrete plant; the discrete
LMIs below are the fallback, and ``discrete_route="direct"`` uses them alone.

The delivered controller (conditioning)
---------------------------------------
Near ``γ_opt`` the controllers have poles running off to infinity, so the controller is
designed at ``γ_b = (1 + backoff)·γ_opt`` (default backoff 0.01) or at an explicit
``gamma=``. It is reached by a short homotopy in γ (:func:`_homotopy`): one level further
from γ_opt (``e = γ/γ_opt − 1`` = the target's ``e`` divided by the step ratio, at most 1),
then steps ×0.1 in ``e`` (×0.2 for singular problems, whose limit form has elimination
levels: a first level 5× the backoff; 10× gave the seed controllers with 5× faster poles
and a third step, measured), shortened
after a failure. Each step is solved in the coordinates of the previous solution, with a
trust region there that bounds the controller gain. The delivered controller is verified
independently (closed loop stable, exact norm ≤ its level); an intermediate level is only
checked for closed-loop stability (its solution serves as the next step's coordinates) and
verified in full when the walk has to step back to it or deliver it — a level that then
fails is marked failed in ``info["homotopy"]`` and the walk steps back further. Each step
is designed 5 % of the way
from the level to γ_opt (at least ``(1 − 1e-4)·level``) so that the solver's tolerance and
the accuracy of the exact norm on a stiff closed loop (fast controller poles: ~1e-5) cannot
push it over (with 1e-4 alone, the singular seed's steps missed their levels by up to
3e-4). On the regular
problems of problems/ this takes two steps; a direct step at the target is cheaper still
but returns controllers with poles 10–1000× faster (measured), which is what the first
step avoids. ``z`` is scaled by ``1/γ_opt`` for this stage. Two routes:

* *Full information + exact estimator* (disturbance feedforward plants): the LMI in
  ``(R, W = F R, L)`` of ``u = F x + L w``, minimising a bound on ``‖[W, L]‖`` with the
  trust region ``R ⪰ ρ I`` (so ``‖F‖ ≤ τ/ρ``: a bound on the feedback gain, hence on the
  controller poles); the controller is ``u = F x̂ + L ŵ`` with the exact estimate
  ``ŵ = D21⁻¹(y − C2 x̂)``, whose error dynamics ``A − B1 D21⁻¹ C2`` are stable and not
  excited. Output-estimation plants use the dual.
* *Elimination form* (all other plants): ``(R, S)`` at the midpoint between ``γ_opt`` and
  the level, minimising ``tr R + tr S`` in the balanced coordinates of the previous
  step (``R = S = Σ``; this keeps the closed-loop Lyapunov matrix, whose condition is
  about ``4 σ_max²``, as well conditioned as the level allows, and drives modes with
  ``σ = 1`` — ``R − S⁻¹`` rank deficient — out of the controller: reduced order); if its
  controller fails, the LMI margin is maximised at bounded trace instead. The controller
  is the minimum-norm solution ``Ω = [[AK, BK], [CK, DK]]`` of the closed-loop BRL at the
  Lyapunov matrix ``[[Σ, N], [Nᵀ, diag σ]]``, ``N = diag(√(σ² − 1))`` on the kept modes
  (``σ − 1/σ > reduced_order_tol·max(1, max(σ − 1/σ))``), at the level; ``‖Ω‖ ≤ τ``
  bounds the fastest pole.

If the requested ``γ_b`` cannot be reached numerically (the singular seed problem's
controller at 1 % backoff already has a pole near 1e4 rad/s; at 0.1 % it is out of reach),
the controller of the lowest verified level is returned with a :class:`UserWarning` and
``info["backoff_achieved"]``; with an explicit ``gamma=`` this raises
:class:`InfeasibleError` instead. ``design.gamma_target`` is always the level the delivered
controller was verified against.

Scaling
-------
The plant is balanced first: a power-of-two diagonal state similarity from
:func:`scipy.linalg.matrix_balance` on ``[[|A|, |B|], [|C|, 0]]`` (bordered to a square
matrix) and power-of-two scalings of ``u`` and ``y``; the controller maps back as
``K = Su K̃ Sy``. ``z`` (hence γ) is scaled for γ_opt only when γ lies far from 1; the
controller stage scales ``z`` by ``1/γ_opt`` (the elimination route, for γ_opt > 1,
``z`` and ``w`` by ``1/√γ_opt`` each).

Compiled form
-------------
Every LMI is ``G0 + Σ_k x_k G_k ⪰ 0`` in a decision vector ``x`` and is built in cvxpy as
``reshape(F @ x + f)`` with ``F``, ``f`` :class:`cvxpy.Parameter` objects
(``Parameter @ Variable`` is DPP). A new plant of the same structure only needs new numbers:
cvxpy then skips canonicalisation. The compiled problems are kept in a module-level LRU
cache keyed by the LMI sizes (:class:`LmiSynthesizer`, :func:`compiled_lmi`);
``info["compile_time"]`` and ``info["solve_time"]`` separate the two costs. A new compiled
problem is canonicalised with placeholder data first, so every solve, cold cache or warm,
takes the same path (parameter substitution, a fresh solver instance, no warm start): the
result is a pure function of the plant, bit-identical whatever was solved before.

With Clarabel (the default) the affine SDPs go to the solver directly by default
(``interface="direct"``, :class:`_ClarabelSDP`): their conic form ``A x + s = b`` with PSD
triangle (and second-order) cones is immediate, so there is nothing to canonicalise and
cvxpy's per-solve parameter substitution, dual recovery and unpacking (~3 ms per SDP,
as much as Clarabel itself on the problem files) are not spent. ``interface="cvxpy"``
keeps the DPP path above (and every other solver uses it); the two are tested to agree.
Clarabel gets the true sparsity of ``A`` (cvxpy's dense Parameters store every entry,
zeros included; the true pattern made the KKT factorisations 2–5× cheaper: n = 24 design
68 s → 12 s), except in the full-information steps of singular problems, see ``fi_kw``.

Solver status
-------------
A γ_opt pass ending "optimal_inaccurate" (Clarabel's "AlmostSolved") is used when its
primal-dual gap is ≤ 1e-5·max(1, γ) and its residuals ≤ 1e-6 (:func:`_acceptable`); the gap
enters ``gamma_opt_accuracy``. If no pass is usable, the γ_opt passes are retried once with
``_RETRY_OPTIONS`` (Clarabel: tolerances 1e-7, at least 1000 iterations;
``info["gamma_retry"]``) before :class:`SolverError` is raised. Controller-stage solves
accept "optimal_inaccurate" as is: their controllers are verified independently.

References
----------
P. Gahinet and P. Apkarian, "A linear matrix inequality approach to H∞ control",
Int. J. Robust Nonlinear Control 4 (1994) 421–448.
T. Iwasaki and R. E. Skelton, "All controllers for the general H∞ control problem: LMI
existence conditions and state space formulas", Automatica 30 (1994) 1307–1317.
"""

from __future__ import annotations

import math
import time
import warnings
from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..assumptions import check_assumptions
from ..bilinear import bilinear_to_continuous, bilinear_to_discrete, tustin_alpha
from ..errors import (
    AssumptionError,
    InfeasibleError,
    LmiGimcError,
    SolverError,
    SystemError_,
)
from ..systems import (
    PlantBlocks,
    as_statespace,
    balance_io,
    balance_states,
    is_continuous,
    partition,
    statespace,
)
from .result import Design, verify_controller

__all__ = [
    "hinfsyn_lmi",
    "LmiSynthesizer",
    "compiled_lmi",
    "sdp_solvers",
    "DEFAULT_SOLVER",
    "clear_cache",
]

DEFAULT_SOLVER = "CLARABEL"
_SOLVED = ("optimal", "optimal_inaccurate")

#: Solver options used when the caller gives none. SCS's own defaults (eps 1e-4) are far
#: too loose for γ to 1e-4; with 1e-8 it is accurate but slow (a first-order method:
#: 2 s on a 3-state plant, over a minute on the 6-state seed problem, against 0.3 s).
#: Clarabel: cvxpy passes the LMI data of its dense Parameters with every entry stored,
#: zeros included; ``input_sparse_dropzeros`` gives Clarabel the true sparsity of the
#: constraint matrix, which makes its KKT factorisation 2-5x cheaper (measured: n = 24
#: design 68 s -> 12 s, seed W2 = 0.1 42 -> 33 ms). ``accept_unknown`` returns the iterate
#: of an "InsufficientProgress" stop as "optimal_inaccurate": γ_opt passes use it only
#: under :func:`_acceptable`, controller stages only after independent verification.
_DEFAULT_OPTIONS: dict[str, dict[str, Any]] = {
    "CLARABEL": {"max_iter": 400, "input_sparse_dropzeros": True, "accept_unknown": True},
    "SCS": {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iters": 50_000},
}

#: Largest controller-stage SDP (decision variables) retried with the complete sparsity
#: pattern after a failure (see :func:`_solve_affine`): n = 12 FI steps have ~110.
_PATTERN_RETRY_MAX_VARS = 200

#: Fraction of its distance to γ_opt by which a homotopy step is designed inside its level.
_INNER = 0.05

#: Clarabel options of the single retry of the γ_opt passes after a failure.
_RETRY_OPTIONS: dict[str, Any] = {"max_iter": 1000, "tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7,
                                  "tol_feas": 1e-7}

_INSTALL_HINTS = {
    "CLARABEL": "pip install clarabel",
    "SCS": "pip install scs",
    "MOSEK": "pip install mosek (needs a licence, see mosek.com)",
    "CVXOPT": "pip install cvxopt",
    "SDPA": "pip install sdpa-python",
    "COPT": "pip install coptpy (needs a licence)",
}


# ----------------------------------------------------------------------------------------
# solvers
# ----------------------------------------------------------------------------------------
def sdp_solvers() -> list[str]:
    """Names of the installed cvxpy solvers that accept semidefinite constraints.

    Determined once per process (cvxpy's ``installed_solvers()`` imports every solver
    interface, ~5 ms: too slow for every design of a sweep).
    """
    return list(_sdp_solvers())


@lru_cache(maxsize=1)
def _sdp_solvers() -> tuple[str, ...]:
    import cvxpy as cp
    from cvxpy.reductions.solvers.defines import SOLVER_MAP_CONIC

    out = []
    for name in cp.installed_solvers():
        cls = SOLVER_MAP_CONIC.get(name)
        if cls is None:
            continue
        names = {c.__name__ for c in getattr(cls, "SUPPORTED_CONSTRAINTS", [])}
        if names & {"PSD", "SvecPSD"}:
            out.append(name)
    return tuple(out)


def _check_solver(solver: str) -> str:
    name = str(solver).upper()
    available = sdp_solvers()
    if name not in available:
        hint = _INSTALL_HINTS.get(name, f"install the {name} cvxpy interface")
        raise SolverError(
            f"solver {solver!r} is not an installed cvxpy SDP solver; installed SDP "
            f"solvers: {available}",
            status="unavailable",
            details={"installed": available},
            hint=f"solver=one of {available}, or {hint}",
        )
    return name


def _raw_report(raw: Any) -> dict[str, Any]:
    """Figures the solver reported (residuals, objectives, iterations), solver-agnostic."""
    rep: dict[str, Any] = {}
    if isinstance(raw, dict) and "info" in raw:  # SCS
        info = raw["info"]
        for key, name in (("iter", "iterations"), ("pobj", "primal_objective"),
                          ("dobj", "dual_objective"), ("res_pri", "primal_residual"),
                          ("res_dual", "dual_residual"), ("gap", "gap"),
                          ("status", "solver_status")):
            if key in info:
                rep[name] = info[key]
        return rep
    for attr, name in (("iterations", "iterations"), ("obj_val", "primal_objective"),
                       ("obj_val_dual", "dual_objective"), ("r_prim", "primal_residual"),
                       ("r_dual", "dual_residual"), ("status", "solver_status")):
        if hasattr(raw, attr):
            val = getattr(raw, attr)
            rep[name] = str(val) if name == "solver_status" else val
    return rep


# ----------------------------------------------------------------------------------------
# compiled affine SDPs
# ----------------------------------------------------------------------------------------
def _entries(m: int) -> int:
    """Entries of the data of one cone: ``m > 0`` an m × m PSD block, ``m < 0`` a
    second-order cone of dimension ``−m``."""
    return m * m if m > 0 else -m


class _AffineSDP:
    """``minimise x[-1]`` subject to ``G_i(x) = G_i0 + Σ_k x_k G_ik ⪰ 0``, DPP-compiled.

    The data ``G_ik`` (shape ``(m_i², nvar)``) and ``G_i0`` (``m_i²``) are cvxpy
    Parameters, so a re-solve with new numbers reuses the canonicalisation. A size
    ``m_i < 0`` is a second-order cone instead: ``G_i(x) = (t, v)`` (vectors of length
    ``−m_i``) with ``‖v‖ ≤ t``.
    """

    def __init__(self, sizes: tuple[int, ...], nvar: int):
        import cvxpy as cp

        self.sizes = sizes
        self.nvar = nvar
        self.x = cp.Variable(nvar)
        self.F = [cp.Parameter((_entries(m), nvar)) for m in sizes]
        self.f = [cp.Parameter(_entries(m)) for m in sizes]
        self.constraints = []
        for m, F, f in zip(sizes, self.F, self.f, strict=True):
            if m < 0:  # second-order cone (t, v): ‖v‖ ≤ t
                v = F @ self.x + f
                self.constraints.append(cp.SOC(v[0], v[1:]))
                continue
            M = cp.reshape(F @ self.x + f, (m, m), order="F")
            self.constraints.append((M + M.T) / 2 >> 0)
        #: objective vector (``e_last`` unless a solve passes another one)
        self.q = cp.Parameter(nvar)
        self.problem = cp.Problem(cp.Minimize(self.q @ self.x), self.constraints)
        #: solver the canonicalisation (cvxpy's solving chain) was last built for
        self._prepared_for: str | None = None

    def _prepare(self, solver: str, options: dict[str, Any]) -> float:
        """Canonicalise for ``solver`` with placeholder data (zeros); return the time (s).

        Every solve then takes cvxpy's cached path (parameter substitution into the
        compiled map), whether this problem is new or was solved before for another plant:
        the result is a function of the data alone (``hinfsyn_lmi`` is pure), not of the
        problem's history nor of which plant happened to trigger the canonicalisation.
        Re-run when the solver changes (cvxpy rebuilds its chain then).
        """
        if self._prepared_for == solver:
            return 0.0
        t0 = time.perf_counter()
        for m, F, f in zip(self.sizes, self.F, self.f, strict=True):
            f.value = np.zeros(_entries(m))
            F.value = np.zeros((_entries(m), self.nvar))
        self.q.value = _unit_objective(self.nvar)
        self.problem.get_problem_data(solver, enforce_dpp=True, solver_opts=options)
        self._prepared_for = solver
        return time.perf_counter() - t0

    def solve(self, data: list[tuple[np.ndarray, np.ndarray]], solver: str,
              options: dict[str, Any], q: np.ndarray | None = None) -> dict[str, Any]:
        """Solve with ``data = [(G0 (m, m), Gk (nvar, m, m)), ...]`` and objective ``qᵀx``
        (default ``x[-1]``); return a result dict (``"duals"``: one matrix per block)."""
        import cvxpy as cp

        try:
            t_prep = self._prepare(solver, options)
        except cp.error.SolverError as err:
            raise SolverError(
                f"cvxpy/{solver} could not compile the LMI problem: {err}",
                status="solver_error", hint="another solver (solver='CLARABEL')") from err
        except (ValueError, TypeError, OverflowError, AttributeError) as err:
            raise SolverError(
                f"cvxpy/{solver} rejected the problem or its options: {err}",
                status="solver_error", hint="check solver_options") from err
        for (G0, Gk), m, F, f in zip(data, self.sizes, self.F, self.f, strict=True):
            k = _entries(m)
            f.value = np.asarray(G0, dtype=float).reshape(k, order="F")
            F.value = np.asarray(Gk, dtype=float).reshape(self.nvar, k).T
        self.q.value = _unit_objective(self.nvar) if q is None else np.asarray(q, dtype=float)
        # clear what the previous solve left (values are set anew by unpack_results, or
        # stay None on failure)
        self.x.value = None
        t0 = time.perf_counter()
        try:
            pdata, chain, inverse = self.problem.get_problem_data(
                solver, enforce_dpp=True, solver_opts=options)
            t1 = time.perf_counter()
            raw = chain.solve_via_data(self.problem, pdata, False, False, options)
            t2 = time.perf_counter()
            with warnings.catch_warnings():
                # "Solution may be inaccurate": the status is handled by the callers
                warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                self.problem.unpack_results(raw, chain, inverse)
        except cp.error.SolverError as err:
            raise SolverError(
                f"cvxpy/{solver} failed: {err}", status="solver_error",
                hint="another solver (solver='SCS' or 'MOSEK'), looser solver_options, or "
                     "check the plant scaling") from err
        except (ValueError, TypeError, OverflowError, AttributeError) as err:  # options
            raise SolverError(
                f"cvxpy/{solver} rejected the problem or its options: {err}",
                status="solver_error", hint="check solver_options") from err
        return {
            "status": self.problem.status,
            "x": None if self.x.value is None else np.array(self.x.value, dtype=float),
            "duals": _cvxpy_duals(self.constraints, self.sizes),
            "compile_time": t_prep + (t1 - t0),
            "solve_time": t2 - t1,
            "report": _raw_report(raw),
        }


#: Clarabel statuses -> cvxpy's status names (the callers use cvxpy's vocabulary)
_CLARABEL_STATUS = {
    "Solved": "optimal", "AlmostSolved": "optimal_inaccurate",
    "PrimalInfeasible": "infeasible", "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "DualInfeasible": "unbounded", "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "user_limit", "MaxTime": "user_limit",
    "NumericalError": "solver_error", "InsufficientProgress": "solver_error",
}

#: name of the direct Clarabel interface in the solver slot of the internal calls
DIRECT_CLARABEL = "CLARABEL (direct)"


@lru_cache(maxsize=64)
def _svec_index(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clarabel's ``PSDTriangleConeT`` vectorisation of an m × m symmetric matrix: the
    upper triangle column by column, off-diagonal entries scaled by √2. Returned as flat
    indices of ``(i, j)`` and of ``(j, i)`` (row-major) and the scale, ``svec(M) =
    scale·(M.flat[ij] + M.flat[ji])/2``."""
    # the lower triangle row by row, transposed, is the upper triangle column by column
    lo_rows, lo_cols = np.tril_indices(m)
    rows, cols = lo_cols, lo_rows
    scale = np.where(rows == cols, 1.0, math.sqrt(2.0))
    return rows * m + cols, cols * m + rows, 0.5 * scale


#: cvxpy-level option names that are not Clarabel settings (``accept_unknown`` is honoured
#: by :func:`clarabel_status`, the sparsity pattern by the callers that build the data)
_NOT_CLARABEL_SETTINGS = ("accept_unknown", "input_sparse_dropzeros", "use_quad_obj")


def clarabel_settings(options: dict[str, Any]):
    """``clarabel.DefaultSettings`` from solver options (quiet unless ``verbose``).

    Raises :class:`SolverError` naming the option for an unknown, read-only, mistyped or
    out-of-range setting (e.g. ``max_iter=-1``: Clarabel's bindings raise OverflowError).
    Shared by the LMI and the Youla methods' direct Clarabel interfaces.
    """
    import clarabel

    st = clarabel.DefaultSettings()
    st.verbose = False
    for key, val in options.items():
        if key in _NOT_CLARABEL_SETTINGS:
            continue
        if not hasattr(st, key):
            raise SolverError(f"unknown Clarabel setting {key!r} in solver_options",
                              status="solver_error",
                              hint="see clarabel.DefaultSettings() for the names")
        try:
            setattr(st, key, val)
        except (TypeError, ValueError, OverflowError, AttributeError) as err:
            raise SolverError(f"Clarabel setting {key!r}={val!r}: {err}",
                              status="solver_error", hint="check solver_options") from err
    return st


def clarabel_status(sol, options: dict[str, Any], has_x: bool) -> str:
    """cvxpy's name for a Clarabel status; with ``accept_unknown`` (as in cvxpy) an
    "InsufficientProgress" stop that returned an iterate counts as "optimal_inaccurate"."""
    raw = str(sol.status)
    if raw == "InsufficientProgress" and options.get("accept_unknown") and has_x:
        return "optimal_inaccurate"
    return _CLARABEL_STATUS.get(raw, "solver_error")


class _ClarabelSDP:
    """The same affine SDP as :class:`_AffineSDP`, handed to Clarabel directly.

    The conic form of ``minimise x[-1] s.t. G_i0 + Σ_k x_k G_ik ⪰ 0`` is immediate:
    ``A x + s = b``, ``s ∈ Π PSDTriangle(m_i)`` with ``b = svec(G_i0)`` and the columns of
    ``A`` the ``−svec(G_ik)`` (symmetric parts). Nothing is canonicalised, so there is no
    compile step to cache; what cvxpy's cached path still spends per solve — parameter
    substitution into its sparse tensor, dual recovery and result unpacking, ~3 ms per SDP
    on the problem files, against 1-10 ms for Clarabel itself — is not spent. The data,
    so the solutions agree with the cvxpy path to the solver's tolerance (tested; the
    floating-point data differ in the last bits, and on ill-conditioned steps the
    iterates can part: every controller is verified either way).
    ``input_sparse_dropzeros=False`` stores the complete pattern of A (what cvxpy passes for
    dense Parameters).
    """

    def __init__(self, sizes: tuple[int, ...], nvar: int):
        self.sizes = sizes
        self.nvar = nvar
        self._objective = None

    def solve(self, data: list[tuple[np.ndarray, np.ndarray]], solver: str,
              options: dict[str, Any], q: np.ndarray | None = None) -> dict[str, Any]:
        import clarabel
        import scipy.sparse as sp

        t0 = time.perf_counter()
        settings = clarabel_settings(options)
        cols_b, cols_A, cones = [], [], []
        for (G0, Gk), m in zip(data, self.sizes, strict=True):
            G0 = np.asarray(G0, dtype=float)
            Gk = np.asarray(Gk, dtype=float)
            if m < 0:  # second-order cone: G0 + Σ x_k G_k = (t, v), ‖v‖ ≤ t
                cols_b.append(G0)
                cols_A.append(-Gk.T)
                cones.append(clarabel.SecondOrderConeT(-m))
                continue
            ij, ji, w = _svec_index(m)
            G0 = G0.reshape(m * m)
            Gk = Gk.reshape(-1, m * m)
            cols_b.append(w * (G0[ij] + G0[ji]))
            cols_A.append((Gk[:, ij] + Gk[:, ji]).T * -w[:, None])
            cones.append(clarabel.PSDTriangleConeT(m))
        Ad = np.vstack(cols_A)
        b = np.concatenate(cols_b)
        if not (np.all(np.isfinite(Ad)) and np.all(np.isfinite(b))):
            raise SolverError("the LMI data contain NaN or inf (a numerical failure upstream, "
                              "e.g. a singular coordinate change)", status="solver_error",
                              hint="scale=True, or a larger backoff")
        rows, ncol = Ad.shape
        At = Ad.T
        if options.get("input_sparse_dropzeros", True):
            mask = At != 0
            var, row = np.nonzero(mask)  # column by column: CSC order
            indptr = np.zeros(ncol + 1, dtype=np.int32)  # int32: scipy skips a downcast
            np.cumsum(mask.sum(axis=1), out=indptr[1:])
            A = sp.csc_matrix((At[var, row], row.astype(np.int32), indptr), shape=Ad.shape)
        else:  # every entry stored, zeros included
            A = sp.csc_matrix((At.ravel(), np.tile(np.arange(rows), ncol),
                               np.arange(0, rows * ncol + 1, rows)), shape=Ad.shape)
        if self._objective is None:  # no quadratic term
            self._objective = sp.csc_matrix((self.nvar, self.nvar))
        Pq = self._objective
        q = _unit_objective(self.nvar) if q is None else np.asarray(q, dtype=float)
        t1 = time.perf_counter()
        try:
            sol = clarabel.DefaultSolver(Pq, q, A, b, cones, settings).solve()
        except Exception as err:  # Clarabel raises plain exceptions on bad data
            raise SolverError(f"Clarabel failed: {err}", status="solver_error",
                              hint="solver='SCS' or 'MOSEK', looser solver_options, or check "
                                   "the plant scaling") from err
        t2 = time.perf_counter()
        raw = str(sol.status)
        has_x = sol.x is not None and len(sol.x) == self.nvar
        status = clarabel_status(sol, options, has_x)
        ok = status in ("optimal", "optimal_inaccurate") and has_x
        return {
            "status": status,
            "x": np.array(sol.x, dtype=float) if ok else None,
            "duals": _unpack_duals(sol.z, self.sizes) if ok else None,
            "compile_time": t1 - t0,
            "solve_time": t2 - t1,
            "report": {"iterations": sol.iterations, "primal_objective": sol.obj_val,
                       "dual_objective": sol.obj_val_dual, "primal_residual": sol.r_prim,
                       "dual_residual": sol.r_dual, "solver_status": raw},
        }


def _unit_objective(nvar: int) -> np.ndarray:
    q = np.zeros(nvar)
    q[-1] = 1.0
    return q


def _cvxpy_duals(constraints, sizes: tuple[int, ...]) -> list[np.ndarray] | None:
    """Dual values of the constraints of :class:`_AffineSDP` (PSD: symmetric matrices)."""
    out = []
    for c, m in zip(constraints, sizes, strict=True):
        val = c.dual_value
        if val is None:
            return None
        if m < 0:
            out.append(np.concatenate([np.atleast_1d(v).ravel() for v in val])
                       if isinstance(val, list) else np.asarray(val, dtype=float).ravel())
        else:
            out.append(_sym(np.asarray(val, dtype=float).reshape(m, m)))
    return out


def _unpack_duals(z, sizes: tuple[int, ...]) -> list[np.ndarray] | None:
    """Clarabel's dual vector as one symmetric matrix per PSD cone (a vector per SOC)."""
    z = np.asarray(z, dtype=float)
    out: list[np.ndarray] = []
    k = 0
    for m in sizes:
        if m < 0:
            out.append(z[k:k - m].copy())
            k -= m
            continue
        t = m * (m + 1) // 2
        ij, ji, w = _svec_index(m)
        Z = np.zeros(m * m)
        Z[ij] = z[k:k + t] / (2 * w)
        Z[ji] = z[k:k + t] / (2 * w)
        out.append(Z.reshape(m, m))
        k += t
    return out if k == z.size else None


_CACHE: OrderedDict[tuple, _AffineSDP | _ClarabelSDP] = OrderedDict()
_CACHE_SIZE = 32


def _get_sdp(sizes: tuple[int, ...], nvar: int, use_cache: bool = True,
             solver: str = DEFAULT_SOLVER) -> tuple[_AffineSDP | _ClarabelSDP, bool]:
    """A compiled SDP for these sizes (from the LRU cache when possible): a
    :class:`_ClarabelSDP` for ``solver=DIRECT_CLARABEL``, else an :class:`_AffineSDP`.

    Returns ``(sdp, cached)``.
    """
    direct = solver == DIRECT_CLARABEL
    key = (tuple(int(m) for m in sizes), int(nvar), direct)
    if use_cache and key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key], True
    sdp = (_ClarabelSDP if direct else _AffineSDP)(*key[:2])
    if use_cache:
        _CACHE[key] = sdp
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return sdp, False


def clear_cache() -> None:
    """Forget every compiled LMI problem (and the shared synthesizers)."""
    _CACHE.clear()
    _compiled.cache_clear()


# ----------------------------------------------------------------------------------------
# linear algebra helpers
# ----------------------------------------------------------------------------------------
def _null(M: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """Orthonormal basis of the null space of ``M`` (columns)."""
    rows, cols = M.shape
    if rows == 0:
        return np.eye(cols)
    _, s, vt = np.linalg.svd(M)
    rank = int(np.sum(s > rtol * max(1.0, s[0]))) if s.size else 0
    return vt[rank:].T.copy()


def _range_split(J: np.ndarray, n: int, rtol: float = 1e-9) -> tuple[np.ndarray, int]:
    """Orthogonal ``Q = [U, V]`` with ``U`` spanning the range of ``J`` (n rows); rank."""
    if J.size == 0:
        return np.eye(n), 0
    U, s, _ = np.linalg.svd(J, full_matrices=True)
    rank = int(np.sum(s > rtol * max(s[0], 1e-300))) if s.size else 0
    if rank == n:
        return np.eye(n), n
    return U, rank


def _sym(M: np.ndarray) -> np.ndarray:
    return (M + M.T) / 2


def _sqrt_factor(M: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(_sym(M))
    return (V * np.sqrt(np.maximum(w, 0.0))) @ V.T


def _expand_factor(M: np.ndarray, floor_rel: float) -> np.ndarray:
    """Symmetric factor ``T`` with ``T Tᵀ = V max(Λ, floor) Vᵀ``, ``floor = floor_rel·λ_max``.

    Used to rescale a variable after a pass (``M = V Λ Vᵀ`` its solution): the solution's
    large directions are normalised to 1, eigenvalues far below the largest — the cone
    boundary (R → singular at the optimum), which the interior-point method resolves well —
    are only scaled as if they were at the floor, so the rescaled data stay well conditioned.
    """
    w, V = np.linalg.eigh(_sym(M))
    floor = max(floor_rel * float(np.max(w)) if w.size else 0.0, 1e-300)
    return (V * np.sqrt(np.maximum(w, floor))) @ V.T


def _cond_psd(M: np.ndarray) -> float:
    w = np.linalg.eigvalsh(_sym(M))
    if w.size == 0:
        return 1.0
    return float(w[-1] / w[0]) if w[0] > 0 else math.inf


# ----------------------------------------------------------------------------------------
# scaling
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Scaling:
    t: np.ndarray   #: state scaling, x = diag(t) x̃
    su: np.ndarray  #: u = diag(su) ũ
    sy: np.ndarray  #: ỹ = diag(sy) y


def _scale_plant(b: PlantBlocks, scale: bool) -> tuple[PlantBlocks, _Scaling]:
    """Balance the plant (power-of-two diagonal scalings, :func:`balance_states` and
    :func:`balance_io`); see the module docstring."""
    if not scale:
        return b, _Scaling(np.ones(b.n), np.ones(b.nu), np.ones(b.ny))
    b, t = balance_states(b)
    b, su, sy = balance_io(b)
    return b, _Scaling(t, su, sy)


# ----------------------------------------------------------------------------------------
# LMI data: Ψ_c + γ Ψ_g + Σ_t c_t sym(K_tᵀ X N_t), X symmetric
# ----------------------------------------------------------------------------------------
@dataclass
class _LmiData:
    """An LMI ``Ψ_c + γ·Ψ_g + Σ_t c_t (K_tᵀ X N_t + N_tᵀ X K_t) ⪯ 0`` in a symmetric X.

    ``terms`` is a list of ``(K_t, N_t, c_t)`` with ``K_t, N_t`` of shape ``(r, m)``.
    """

    Psi_c: np.ndarray
    Psi_g: np.ndarray
    terms: list[tuple[np.ndarray, np.ndarray, float]]

    @property
    def m(self) -> int:
        return self.Psi_c.shape[0]

    def congruence(self, L: np.ndarray) -> _LmiData:
        """The same LMI in the variable X̃ with X = L X̃ Lᵀ."""
        return _LmiData(self.Psi_c, self.Psi_g, [(L.T @ K, L.T @ N, c)
                                                 for K, N, c in self.terms])

    def restrict(self, U: np.ndarray) -> _LmiData:
        """X = U X_u Uᵀ (valid when the other blocks of X do not enter)."""
        return self.congruence(U)

    def project(self, W: np.ndarray) -> _LmiData:
        return _LmiData(W.T @ self.Psi_c @ W, W.T @ self.Psi_g @ W,
                        [(K @ W, N @ W, c) for K, N, c in self.terms])

    def coefficients(self, E: np.ndarray) -> np.ndarray:
        """Coefficient matrices of the basis matrices ``E`` (shape (nb, r, r))."""
        out = np.zeros((E.shape[0], self.m, self.m))
        for K, N, c in self.terms:
            T = K.T[None] @ E @ N[None]
            out += c * (T + T.transpose(0, 2, 1))
        return out

    def value(self, X: np.ndarray, gamma: float) -> np.ndarray:
        return self.Psi_c + gamma * self.Psi_g + self.coefficients(X[None])[0]


def _lmi_level0(b: PlantBlocks, discrete: bool, which: str) -> tuple[_LmiData, np.ndarray]:
    """The projected R-LMI (``which="R"``) or S-LMI (``"S"``) and its null-space basis.

    R: ``N12 = null [B2ᵀ D12ᵀ] = [N_x; N_z]``; with ``K = Aᵀ N_x + C1ᵀ N_z`` the projected
    ``(x, z)`` block is ``sym(Kᵀ R N_x) − γ N_zᵀ N_z`` in continuous time and
    ``Kᵀ R K − N_xᵀ R N_x − γ N_zᵀ N_z`` in discrete time. S is the dual (``A ↔ Aᵀ``,
    ``B1 ↔ C1ᵀ``, ``B2 ↔ C2ᵀ``, ``D12 ↔ D21ᵀ``, ``D11 ↔ D11ᵀ``).
    """
    n = b.n
    if which == "R":
        A, B1, C1, D11 = b.A, b.B1, b.C1, b.D11
        Nfull = _null(np.hstack([b.B2.T, b.D12.T]))
    else:
        A, B1, C1, D11 = b.A.T, b.C1.T, b.B1.T, b.D11.T
        Nfull = _null(np.hstack([b.C2, b.D21]))
    nz, nw = C1.shape[0], B1.shape[1]
    m1 = Nfull.shape[1]
    W = np.zeros((n + nz + nw, m1 + nw))
    W[:n + nz, :m1] = Nfull
    W[n + nz:, m1:] = np.eye(nw)
    M0 = np.zeros((n + nz + nw, n + nz + nw))
    M0[:n, n + nz:] = B1
    M0[n:n + nz, n + nz:] = D11
    M0 = M0 + M0.T
    Mg = np.zeros_like(M0)
    Mg[n:, n:] = -np.eye(nz + nw)
    Nx, Nz = Nfull[:n], Nfull[n:]
    K = np.hstack([A.T @ Nx + C1.T @ Nz, np.zeros((n, nw))])
    N = np.hstack([Nx, np.zeros((n, nw))])
    if discrete:
        terms = [(K, K, 0.5), (N, N, -0.5)]
    else:
        terms = [(K, N, 1.0)]
    return _LmiData(W.T @ M0 @ W, W.T @ Mg @ W, terms), Nfull


@dataclass
class _Reduced:
    """The limit form of one of the two LMIs after eliminating the blocks that go to ∞.

    The variable is ``X_u`` (``r × r``) with ``X = U X_u Uᵀ + (blocks → ∞)``;
    ``lmi`` is None when the whole variable went to infinity; ``extra`` are the
    variable-free LMIs (in γ only) the elimination lemma left behind.
    """

    U: np.ndarray
    lmi: _LmiData | None
    extra: list[_LmiData]
    levels: int
    infinite: bool = False  #: the whole variable tends to infinity (DF / OE structure)

    @property
    def r(self) -> int:
        return 0 if (self.lmi is None or self.infinite) else self.U.shape[1]


def _reduce(lmi: _LmiData, n: int, discrete: bool, rtol: float = 1e-9) -> _Reduced:
    """Eliminate, level by level, the blocks of X that do not enter the LMI.

    Continuous time (one term ``sym(Kᵀ X N)``): with ``U`` spanning the range of ``N``
    and ``V`` its complement, ``X_vv`` does not enter (it goes to ∞ in the limit form),
    and the free ``X_vu`` enters as ``sym((VᵀK)ᵀ X_vu (UᵀN))``; the elimination lemma
    replaces it by the two projections onto ``null(VᵀK)`` (an LMI in ``X_uu`` of the same
    form, treated again) and onto ``null(UᵀN)`` (free of X). The recursion follows the
    infinite-zero structure of the singular problem (``D12 = 0`` with ``C1 B2 = 0`` …).
    Discrete time: X enters through ``Kᵀ X K`` and ``Nᵀ X N`` only; one level.
    """
    U = np.eye(n)
    extra: list[_LmiData] = []
    levels = 0
    while True:
        r = U.shape[1]
        if r == 0:
            return _Reduced(U, None, extra, levels)
        J = np.hstack([N for _, N, _ in lmi.terms] + ([K for K, _, _ in lmi.terms]
                                                      if discrete else []))
        Q, r1 = _range_split(J, r, rtol)
        if r1 == r:
            return _Reduced(U, lmi, extra, levels)
        levels += 1
        Uu, Vv = Q[:, :r1], Q[:, r1:]
        if discrete:
            return _Reduced(U @ Uu, lmi.restrict(Uu), extra, levels)
        (K, N, c), = lmi.terms
        P = Vv.T @ K
        Nu = Uu.T @ N
        WQ = _null(Nu)
        if WQ.shape[1]:
            extra.append(_LmiData(WQ.T @ lmi.Psi_c @ WQ, WQ.T @ lmi.Psi_g @ WQ, []))
        WP = _null(P)
        if WP.shape[1] == 0:
            return _Reduced(U @ Uu, None, extra, levels)
        lmi = _LmiData(WP.T @ lmi.Psi_c @ WP, WP.T @ lmi.Psi_g @ WP,
                       [(Uu.T @ K @ WP, Nu @ WP, c)])
        U = U @ Uu


@lru_cache(maxsize=64)
def _basis_pairs(r: int) -> np.ndarray:
    """Index pairs (i ≤ j) of the symmetric basis of r × r matrices (cached, read-only)."""
    out = np.array([(i, j) for i in range(r) for j in range(i, r)], dtype=int).reshape(-1, 2)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=64)
def _basis_mats(r: int) -> np.ndarray:
    """The symmetric basis matrices ``E_ij + E_ji`` (i < j) and ``E_ii`` (cached, read-only)."""
    pairs = _basis_pairs(r)
    E = np.zeros((len(pairs), r, r))
    k = np.arange(len(pairs))
    E[k, pairs[:, 0], pairs[:, 1]] = 1.0
    E[k, pairs[:, 1], pairs[:, 0]] = 1.0
    E.setflags(write=False)
    return E


@lru_cache(maxsize=64)
def _triu(r: int) -> tuple[np.ndarray, np.ndarray]:
    return np.triu_indices(r)


def _similar(b: PlantBlocks, G: np.ndarray) -> PlantBlocks:
    """The plant in coordinates ``x = G x̂``."""
    n, nw = b.n, b.nw
    X = np.linalg.solve(G, np.hstack([b.A @ G, b.B1, b.B2]))  # one factorisation
    return PlantBlocks(X[:, :n], X[:, n:n + nw], X[:, n + nw:],
                       b.C1 @ G, b.C2 @ G, b.D11, b.D12, b.D21, b.D22, b.dt)


def _spectral(M: np.ndarray) -> float:
    return float(np.linalg.norm(M, 2)) if M.size else 0.0


def _margin(eps: float, *mats: np.ndarray) -> float:
    """Strictness margin ``eps·max‖M‖₂`` of an LMI whose data are ``mats``."""
    if eps == 0:
        return 0.0
    return eps * max([1e-300] + [_spectral(M) for M in mats])


# ----------------------------------------------------------------------------------------
# structure of a plant
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Structure:
    """The two LMIs at level 0 (balanced coordinates) and their limit forms."""

    R0: _LmiData
    S0: _LmiData
    N12: np.ndarray
    N21: np.ndarray
    R: _Reduced
    S: _Reduced


def _feedforward(A, B, C, D, discrete: bool) -> bool:
    """D square, well conditioned and A − B D^{-1} C stable (DF / OE structure), with the
    stability margin of :func:`_stable_split` (a slow weight pole at −2.5e-6 beside a
    fast one at −1e4 is stable, which a margin relative to the spectral radius denied)."""
    if D.shape[0] != D.shape[1] or D.size == 0 or np.linalg.cond(D) > 1e8:
        return False
    return _stable_split(A - B @ np.linalg.solve(D, C), discrete).shape[1] == 0


def _stable_split(A: np.ndarray, discrete: bool) -> np.ndarray:
    """Orthonormal basis of the invariant subspace of the modes of A that are not clearly
    stable (ordered real Schur form; the other modes have Re λ < −1e-12·max(1, ‖A‖) or
    |λ| < 1 − 1e-12)."""
    scale = max(1.0, float(np.linalg.norm(A, 1)))
    if discrete:
        def keep(re, im):
            return np.hypot(re, im) >= 1 - 1e-12
    else:
        def keep(re, im):
            return re >= -1e-12 * scale
    _, Z, k = sla.schur(A, output="real", sort=keep)
    return Z[:, :k].copy()


def _partial_feedforward(A, B1, C1, C2, D11, D21, discrete: bool) -> _Reduced | None:
    """Limit form of the S-LMI when D21 is square and invertible (dually the R-LMI).

    With ``Ã = A − B1 D21⁻¹ C2`` the projected S-LMI is
    ``[[sym(S Ã) − γ C̄ᵀC̄, C̃ᵀ], [C̃, −γI]] ⪯ 0`` (continuous; ``ÃᵀSÃ − S`` in discrete
    time), ``C̄ = D21⁻¹C2``, ``C̃ = C1 − D11 D21⁻¹ C2``. On the stable invariant subspace of
    Ã, S goes to infinity in the limit; what remains is the same LMI on the other modes,
    ``S_u = Uᵀ S U`` with U an orthonormal basis of their invariant subspace.
    """
    n = A.shape[0]
    if D21.shape[0] != D21.shape[1] or D21.size == 0 or np.linalg.cond(D21) > 1e8:
        return None
    Cb = np.linalg.solve(D21, C2)
    At = A - B1 @ Cb
    U = _stable_split(At, discrete)
    k = U.shape[1]
    if k == n:
        return None
    if k == 0:
        return _Reduced(np.zeros((n, 0)), None, [], 0, infinite=True)
    nz = C1.shape[0]
    Au = U.T @ At @ U
    Cbu = Cb @ U
    Ctu = (C1 - D11 @ Cb) @ U
    m = k + nz
    Psi_c = np.zeros((m, m))
    Psi_c[k:, :k] = Ctu
    Psi_c[:k, k:] = Ctu.T
    Psi_g = np.zeros((m, m))
    Psi_g[:k, :k] = -Cbu.T @ Cbu
    Psi_g[k:, k:] = -np.eye(nz)
    K = np.hstack([Au, np.zeros((k, nz))])
    N = np.hstack([np.eye(k), np.zeros((k, nz))])
    terms = [(K, K, 0.5), (N, N, -0.5)] if discrete else [(K, N, 1.0)]
    return _Reduced(U, _LmiData(Psi_c, Psi_g, terms), [], 0)


def _structure(b: PlantBlocks, discrete: bool) -> _Structure:
    n = b.n
    R0, N12 = _lmi_level0(b, discrete, "R")
    S0, N21 = _lmi_level0(b, discrete, "S")
    Rr = _reduce(R0, n, discrete)
    Sr = _reduce(S0, n, discrete)
    # Disturbance feedforward (D21 invertible, A − B1 D21⁻¹ C2 stable): with
    # N21 ∝ [I; −D21⁻¹C2] the projected S-LMI is a Lyapunov inequality for the stable
    # A − B1 D21⁻¹ C2 bordered by a −γI block, so S = αS_d (S_d ≻ 0 a Lyapunov solution)
    # satisfies it for every γ > 0 once α is large, and S⁻¹ → 0 removes S from the
    # coupling (Finsler's lemma): the limit form keeps the R-LMI and R_uu ⪰ 0 only.
    # Output estimation (D12 invertible, A − B2 D12⁻¹ C1 stable) is the dual case.
    if _feedforward(b.A, b.B1, b.C2, b.D21, discrete):
        Sr = _Reduced(np.zeros((n, 0)), None, [], Sr.levels, infinite=True)
    elif _feedforward(b.A.T, b.C1.T, b.B2.T, b.D12.T, discrete):
        Rr = _Reduced(np.zeros((n, 0)), None, [], Rr.levels, infinite=True)
    if not Sr.infinite:
        red = _partial_feedforward(b.A, b.B1, b.C1, b.C2, b.D11, b.D21, discrete)
        if red is not None and not red.infinite:
            Sr = red
    if not Rr.infinite:
        red = _partial_feedforward(b.A.T, b.C1.T, b.B1.T, b.B2.T, b.D11.T, b.D12.T, discrete)
        if red is not None and not red.infinite:
            Rr = red
    return _Structure(R0, S0, N12, N21, Rr, Sr)


# ----------------------------------------------------------------------------------------
# γ_opt: limit form + rescaling passes
# ----------------------------------------------------------------------------------------
def _gamma_blocks(st: _Structure, LR: np.ndarray, LS: np.ndarray,
                  eps: float) -> tuple[list[tuple[np.ndarray, np.ndarray]], int]:
    """Data ``(G0, Gk)`` of the limit-form γ problem in X̃ (``X_u = L X̃ Lᵀ``); nvar.

    Blocks in order: the R-LMI, the S-LMI, the variable-free LMIs, the coupling.
    """
    rR, rS = st.R.r, st.S.r
    ER, ES = _basis_mats(rR), _basis_mats(rS)
    nr, ns = len(ER), len(ES)
    nvar = nr + ns + 1
    data: list[tuple[np.ndarray, np.ndarray]] = []

    def add(lmi: _LmiData, coeffs: np.ndarray | None, offset: int):
        m = lmi.m
        if m == 0:
            return
        G = np.zeros((nvar, m, m))
        if coeffs is not None and len(coeffs):
            G[offset:offset + len(coeffs)] = -coeffs
        G[-1] = -lmi.Psi_g
        data.append((-lmi.Psi_c - _margin(eps, lmi.Psi_c, lmi.Psi_g) * np.eye(m), G))

    if rR:
        lmi_r = st.R.lmi.congruence(LR)
        add(lmi_r, lmi_r.coefficients(ER), 0)
    if rS:
        lmi_s = st.S.lmi.congruence(LS)
        add(lmi_s, lmi_s.coefficients(ES), nr)
    for lmi in st.R.extra + st.S.extra:
        add(lmi, None, 0)
    # coupling (limit form) [[R_u, U_Rᵀ U_S], [U_Sᵀ U_R, S_u]] ⪰ 0 in R_u = L_R R̃ L_Rᵀ,
    # S_u = L_S S̃ L_Sᵀ (the congruence blkdiag(L_R, L_S) is applied by the caller's W)
    mC = rR + rS
    if mC:
        H = st.R.U.T @ st.S.U if rR else np.zeros((0, rS))
        Ck = np.zeros((nvar, mC, mC))
        Ck[:nr, :rR, :rR] = LR @ ER @ LR.T
        Ck[nr:nr + ns, rR:, rR:] = LS @ ES @ LS.T
        C0 = np.zeros((mC, mC))
        C0[:rR, rR:] = H
        C0[rR:, :rR] = H.T
        data.append((C0, Ck))
    return data, nvar


def _congruent(data: list[tuple[np.ndarray, np.ndarray]],
               W: list[np.ndarray]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each block ``G(x) ⪰ 0`` replaced by the equivalent ``Wᵀ G(x) W ⪰ 0``."""
    out = []
    for (G0, Gk), w in zip(data, W, strict=True):
        if _is_diag(w):
            d = np.diag(w)
            dd = d[:, None] * d[None, :]
            out.append((G0 * dd, Gk * dd[None]))
        else:
            out.append((w.T @ G0 @ w, np.matmul(np.matmul(w.T, Gk), w)))
    return out


def _is_diag(M: np.ndarray) -> bool:
    return not np.any(M - np.diag(np.diag(M)))


def _equilibrate(st: _Structure, iters: int = 8) -> tuple[np.ndarray, np.ndarray,
                                                          list[np.ndarray]]:
    """Diagonal scalings that equilibrate the data of the γ problem (first pass).

    ``L_R = diag(ℓ_R)``, ``L_S = diag(ℓ_S)`` (the coefficient of ``X̃_ab`` scales by
    ``ℓ_a ℓ_b``) and block congruences ``W_i = diag(w_i)`` (entry ``(p, q)`` scales by
    ``w_p w_q``), by symmetric Ruiz iterations on the entry magnitudes: every row of every
    block and every variable index then has its largest entry near 1. Returns
    ``(L_R, L_S, W)``.
    """
    rR, rS = st.R.r, st.S.r
    data, nvar = _gamma_blocks(st, np.eye(rR), np.eye(rS), 0.0)
    pairs = [_basis_pairs(rR), _basis_pairs(rS) + rR]
    ia = np.concatenate([p[:, 0] for p in pairs] + [np.zeros(1, dtype=int)])
    ib = np.concatenate([p[:, 1] for p in pairs] + [np.zeros(1, dtype=int)])
    mags = [(np.abs(G0), np.abs(Gk)) for G0, Gk in data]
    lg = np.zeros(rR + rS)        # log2 of ℓ (R indices first, then S)
    wl = [np.zeros(G0.shape[0]) for G0, _ in data]
    with np.errstate(divide="ignore"):
        logs = [(np.log2(A0), np.log2(Ak)) for A0, Ak in mags]
    for _ in range(iters):
        sk = lg[ia] + lg[ib]
        sk[-1] = 0.0              # γ is not scaled
        colmax = np.full(rR + rS, -np.inf)
        for (_, Lk), w in zip(logs, wl, strict=True):
            ww = w[:, None] + w[None, :]
            kmax = (Lk[:-1] + ww[None]).max(axis=(1, 2)) + sk[:-1]
            np.maximum.at(colmax, ia[:-1], kmax)
            np.maximum.at(colmax, ib[:-1], kmax)
        ok = np.isfinite(colmax)
        lg[ok] -= 0.5 * colmax[ok]
        sk = lg[ia] + lg[ib]
        sk[-1] = 0.0
        for (L0, Lk), w in zip(logs, wl, strict=True):
            ww = w[:, None] + w[None, :]
            rows = np.maximum((L0 + ww).max(axis=1),
                              (Lk + ww[None] + sk[:, None, None]).max(axis=(0, 2)))
            ok = np.isfinite(rows)
            w[ok] -= 0.5 * rows[ok]
    lR, lS = np.exp2(np.round(lg[:rR])), np.exp2(np.round(lg[rR:]))
    W = [np.diag(np.exp2(np.round(w))) for w in wl]
    return np.diag(lR), np.diag(lS), W


def _gamma_pass(st: _Structure, LR: np.ndarray, LS: np.ndarray, W: list[np.ndarray],
                eps: float, solver: str, options: dict, use_cache: bool, *,
                margin: float | list[np.ndarray] = 0.0,
                weights: np.ndarray | None = None) -> dict[str, Any]:
    """One solve of the limit-form γ problem with X_u = L X̃ Lᵀ (R and S) and the block
    congruences W; the result holds the blocks' slacks ``Wᵀ G(x) W`` (``"slacks"``), the
    data solved (``"data"``) and the duals.

    ``margin``: every block ``Wᵀ G(x) W ⪰ margin·I`` (or ``⪰ margin[i]``) instead of
    ``⪰ 0``. ``weights``: the
    objective is ``γ − Σ_i weights_i tr(Wᵀ G_i(x) W)`` instead of γ (see
    :func:`_certified_bounds`).
    """
    raw, nvar = _gamma_blocks(st, LR, LS, eps)
    if not raw:
        raise SolverError("the limit-form γ problem has no constraint (both R and S go to "
                          "infinity): γ_opt = 0", status="degenerate",
                          hint="check the plant: z can be cancelled exactly")
    data = _congruent(raw, W)
    sizes = tuple(G0.shape[0] for G0, _ in data)
    q = None
    if weights is not None:
        q = _unit_objective(nvar) - sum(
            wt * np.trace(Gk, axis1=1, axis2=2) for wt, (_, Gk) in zip(weights, data,
                                                                        strict=True))
    if margin is None or isinstance(margin, float | int) and not margin:
        solved = data
    elif isinstance(margin, float | int):
        solved = [(G0 - margin * np.eye(G0.shape[0]), Gk) for G0, Gk in data]
    else:
        solved = [(G0 - M, Gk) for (G0, Gk), M in zip(data, margin, strict=True)]
    sdp, cached = _get_sdp(sizes, nvar, use_cache, solver)
    res = sdp.solve(solved, solver, options, q)
    res["cached"] = cached
    res["sizes"] = sizes
    res["data"] = data
    if res["x"] is not None:
        x = res["x"]
        nr = st.R.r * (st.R.r + 1) // 2
        ns = st.S.r * (st.S.r + 1) // 2
        ER, ES = _basis_mats(st.R.r), _basis_mats(st.S.r)
        res.update(gamma=float(x[-1]),
                   Rt=np.einsum("k,kij->ij", x[:nr], ER) if nr else np.zeros((0, 0)),
                   St=np.einsum("k,kij->ij", x[nr:nr + ns], ES) if ns else np.zeros((0, 0)),
                   slacks=[G0 + np.einsum("k,kij->ij", x, Gk) for G0, Gk in data])
    return res


def _psd_margin(M: np.ndarray, scale: float) -> float:
    """``λ_min(M)`` over the rounding allowance ``8·m·ε_mach·scale`` (``scale``: a bound on
    the Frobenius norm of the terms M was summed from); > 1 certifies ``M ≻ 0``."""
    if M.size == 0:
        return math.inf
    lam = float(np.linalg.eigvalsh(_sym(M))[0])
    tol = 8.0 * M.shape[0] * np.finfo(float).eps * max(scale, np.finfo(float).tiny)
    return lam / tol


def _slack_margin(data, x: np.ndarray) -> float:
    """Smallest :func:`_psd_margin` of the blocks ``G0 + Σ x_k G_k``."""
    out = math.inf
    for G0, Gk in data:
        S = G0 + np.einsum("k,kij->ij", x, Gk)
        scale = np.linalg.norm(G0) + float(np.abs(x) @ np.linalg.norm(Gk, axis=(1, 2)))
        out = min(out, _psd_margin(S, scale))
    return out


def _original_x(st: _Structure, LR, LS, res: dict[str, Any], LR0, LS0) -> np.ndarray:
    """The decision vector of a pass in the variables of the base coordinates
    ``R_u = L_R0 R̂ L_R0ᵀ`` (diagonal L_R0, L_S0)."""
    Ru = LR @ res["Rt"] @ LR.T
    Su = LS @ res["St"] @ LS.T
    r0, s0 = np.diag(LR0), np.diag(LS0)
    Ru = Ru / np.outer(r0, r0)
    Su = Su / np.outer(s0, s0)
    pr, ps = _basis_pairs(st.R.r), _basis_pairs(st.S.r)
    return np.concatenate([Ru[pr[:, 0], pr[:, 1]], Su[ps[:, 0], ps[:, 1]],
                           [res["gamma"]]])


def _rounding_allowance(data, x: np.ndarray) -> list[float]:
    """Per block, the rounding allowance of :func:`_psd_margin` for ``G0 + Σ x_k G_k``."""
    out = []
    for G0, Gk in data:
        scale = np.linalg.norm(G0) + float(np.abs(x) @ np.linalg.norm(Gk, axis=(1, 2)))
        out.append(8.0 * G0.shape[0] * np.finfo(float).eps * scale)
    return out


def _base_data(st: _Structure, base) -> list[tuple[np.ndarray, np.ndarray]]:
    """The γ problem's data in the base (equilibrated) coordinates, computed once per
    :func:`_gamma_opt` (``base`` carries it after the first call). The diagonal
    power-of-two scalings make them an exact transform of the unscaled data, which is
    what the certificates are checked on."""
    if len(base) > 3:
        return base[3]
    LR0, LS0, W0 = base[:3]
    data0, _ = _gamma_blocks(st, LR0, LS0, 0.0)
    return _congruent(data0, W0)


def _upper_bound(st: _Structure, LR, LS, W, last: dict[str, Any], base, *, eps: float,
                 solver: str, options: dict,
                 use_cache: bool) -> tuple[float | None, dict[str, Any]]:
    """A certified upper bound on the infimum: γ of a point whose blocks, evaluated on the
    data in the original variables (not on the congruent data solved), are positive
    definite beyond the rounding allowance (:func:`_slack_margin` > 1).

    The point solves the γ problem with each original block ``⪰ τ_i I`` (in the solved
    coordinates ``τ_i W_iᵀ W_i``), ``τ_i`` four rounding allowances at the last pass's
    solution; raised 30× (twice) when the check fails."""
    LR0, LS0, W0 = base[:3]
    data0 = _base_data(st, base)
    T = [np.linalg.solve(w0, w) for w0, w in zip(W0, W, strict=True)]
    tau = [4.0 * a for a in _rounding_allowance(
        data0, _original_x(st, *last["coords"][:2], last, LR0, LS0))]
    log: dict[str, Any] = {"tries": []}
    for _ in range(3):
        marg = [t * (u.T @ u) for t, u in zip(tau, T, strict=True)]
        res = _gamma_pass(st, LR, LS, W, eps, solver, options, use_cache, margin=marg)
        lam = (_slack_margin(data0, _original_x(st, LR, LS, res, LR0, LS0))
               if res["x"] is not None else -math.inf)
        log["tries"].append({"tau": max(tau), "status": res["status"], "psd_margin": lam,
                             "gamma": res.get("gamma")})
        if res["x"] is not None and lam > 1.0:
            return float(res["gamma"]), log
        tau = [30.0 * t for t in tau]
    return None, log


def _repaired_dual(data, Z: list[np.ndarray], nvar: int) -> tuple[float, float, float]:
    """Weak-duality lower bound from approximate duals ``Z`` of ``min γ s.t. G_i(x) ⪰ 0``.

    ``Z_i = F_i F_iᵀ`` is moved to ``F_i (I + D_i) F_iᵀ`` with the least-squares ``D``
    (in the span of ``F_iᵀ G_ik F_i``) that satisfies the dual equality constraints
    ``Σ_i ⟨G_ik, ·⟩ = c_k`` (``c = e_γ``) exactly; the moved duals are positive
    semidefinite whenever ``λ_min(I + D) ≥ 0``, and then ``−Σ ⟨G_i0, ·⟩`` bounds the
    infimum from below up to ``Σ_k x_k r_k`` at the optimum x, r the residual left of the
    dual constraints (rounding). Returns ``(bound, min_i λ_min(I + D_i), r)``.
    """
    c = _unit_objective(nvar)
    Fs, Hs = [], []
    r = c.copy()
    for (_, Gk), z in zip(data, Z, strict=True):
        w, V = np.linalg.eigh(_sym(z))
        F = V * np.sqrt(np.maximum(w, 0.0))
        H = np.matmul(np.matmul(F.T, Gk), F).reshape(nvar, -1)
        r -= H @ np.eye(F.shape[0]).ravel()      # ⟨G_ik, Z_i⟩ = tr(Fᵀ G_ik F)
        Fs.append(F)
        Hs.append(H)
    M = sum(H @ H.T for H in Hs)
    y = np.linalg.lstsq(M, r, rcond=None)[0]
    for _ in range(2):  # iterative refinement of the least-squares solution
        y += np.linalg.lstsq(M, r - M @ y, rcond=None)[0]
    lam, bound, left = math.inf, 0.0, c.copy()
    for (G0, Gk), F, H in zip(data, Fs, Hs, strict=True):
        m = F.shape[0]
        D = (y @ H).reshape(m, m)
        lam = min(lam, float(np.linalg.eigvalsh(_sym(D))[0]) + 1.0)
        Zr = F @ (np.eye(m) + D) @ F.T
        bound -= float(np.sum(G0 * Zr))
        left -= Gk.reshape(nvar, -1) @ Zr.ravel()
    return bound, lam, left


def _lower_bound(st: _Structure, res: dict[str, Any],
                 base) -> tuple[float | None, dict[str, Any]]:
    """A certified lower bound on the infimum from the duals of a solved pass
    (:func:`_repaired_dual`, on the data in the original variables: the duals map back as
    ``W Z Wᵀ``), or None when the moved duals are not positive semidefinite or the dual
    constraints cannot be met."""
    if res.get("x") is None or res.get("duals") is None:
        return None, {"reason": "no duals"}
    _, _, W = res["coords"]
    LR0, LS0, W0 = base[:3]
    data0 = _base_data(st, base)
    T = [np.linalg.solve(w0, w) for w0, w in zip(W0, W, strict=True)]
    Z0 = [t @ z @ t.T for t, z in zip(T, res["duals"], strict=True)]
    bound, lam, left = _repaired_dual(data0, Z0, res["x"].size)
    # the residual left enters as Σ x_k r_k: bounded with ten times the pass's solution
    x = _original_x(st, *res["coords"][:2], res, LR0, LS0)
    slack = 10.0 * float(np.abs(left) @ np.maximum(np.abs(x), 1.0))
    log = {"bound": bound - slack, "min_eig": lam, "residual_term": slack}
    if lam > 1e-3:
        return bound - slack, log
    return None, log


def _status_error(res: dict, what: str, solver: str) -> SolverError:
    status = res["status"]
    details = dict(res.get("report", {}))
    if status in ("infeasible", "infeasible_inaccurate"):
        return InfeasibleError(
            f"{what}: the LMIs are infeasible", status=status, details=details,
            hint="a larger gamma target; check that the plant is stabilisable/detectable")
    return SolverError(
        f"{what}: {solver} did not return an optimal solution (solver report: {details})",
        status=status, details=details,
        hint="solver='CLARABEL' (default) or 'MOSEK'; solver_options (e.g. "
             "{'max_iter': 1000}); scale=True; or regularise the plant (a small W2)")


def _gap(res: dict[str, Any]) -> float:
    rep = res.get("report", {})
    g = res.get("gamma", math.nan)
    try:
        return abs(float(rep.get("primal_objective", g)) - float(rep.get("dual_objective", g)))
    except (TypeError, ValueError):
        return math.inf


def _acceptable(res: dict[str, Any]) -> bool:
    """Optimal, or "optimal_inaccurate" with a relative duality gap ≤ 1e-5 and residuals
    ≤ 1e-6 (Clarabel's "AlmostSolved" on LMIs whose optimum lies on a thin face)."""
    if res.get("x") is None:
        return False
    if res["status"] == "optimal":
        return True
    if res["status"] != "optimal_inaccurate":
        return False
    rep = res.get("report", {})
    resid = max(float(rep.get("primal_residual", 0.0) or 0.0),
                float(rep.get("dual_residual", 0.0) or 0.0))
    return _gap(res) <= 1e-5 * max(1.0, abs(res["gamma"])) and resid <= 1e-6


def _solve_pass(st: _Structure, coords, eps: float, solver: str, options: dict,
                use_cache: bool) -> dict[str, Any]:
    """One γ pass in ``coords = (L_R, L_S, W)``; a pass that Clarabel does not finish is
    retried with its own equilibration toggled, a larger static regularisation, then a
    shorter step (each rescued passes of population problems, see docs/lmi.md)."""
    res = _gamma_pass(st, *coords, eps, solver, options, use_cache)
    if res["x"] is None and solver == DIRECT_CLARABEL:
        for extra in ({"equilibrate_enable": not options.get("equilibrate_enable", True)},
                      {"static_regularization_constant": 1e-6},
                      {"max_step_fraction": 0.95}):
            again = _gamma_pass(st, *coords, eps, solver, {**options, **extra}, use_cache)
            if again["x"] is not None:
                again["retry_options"] = extra
                return {**again, "coords": coords}
    return {**res, "coords": coords}


def _rescaled(res: dict[str, Any], congruence: bool, floor: float):
    """Coordinates of the next pass: the solution's expanding directions at 1, in the
    variables and (``congruence``) in each block's slack."""
    LR, LS, W = res["coords"]
    if congruence:
        W = [w @ np.linalg.inv(_expand_factor(sl, floor))
             for w, sl in zip(W, res["slacks"], strict=True)]
    if LR.size:
        LR = LR @ _expand_factor(res["Rt"], floor)
    if LS.size:
        LS = LS @ _expand_factor(res["St"], floor)
    return LR, LS, W


def _pass_record(res: dict[str, Any]) -> dict[str, Any]:
    return {"gamma": res.get("gamma"), "status": res["status"],
            "compile_time": res["compile_time"], "solve_time": res["solve_time"],
            "cached": res["cached"], **{f"solver_{k}": v for k, v in res["report"].items()}}


def _run_passes(st: _Structure, base, *, congruence: bool, max_passes: int,
                pass_rtol: float, **kw) -> dict[str, Any]:
    """Rescaling passes from the base coordinates until γ changes by ≤ ``pass_rtol``
    relative, or lies that close above the certified lower bound of a pass
    (:func:`_lower_bound`), or a pass fails. A pass below the certified lower bound
    (its solution is not feasible) ends the run and is not used."""
    passes: list[dict[str, Any]] = []
    solved: list[dict[str, Any]] = []
    lower, res, coords = None, {}, base[:3]
    for _ in range(max_passes):
        try:
            res = _solve_pass(st, coords, **kw)
        except SolverError as err:
            if not solved:
                raise
            passes.append({"status": err.status, "note": f"solver failed ({err}): stopped"})
            break
        passes.append(_pass_record(res))
        if res["x"] is None or res["status"] not in _SOLVED:
            passes[-1]["note"] = "no solution: stopped"
            break
        bound, _ = _lower_bound(st, res, base)
        passes[-1]["lower_bound"] = bound
        gam = res["gamma"]
        if lower is not None and gam < lower - 1e-9 * abs(lower):
            passes[-1]["note"] = "below the certified lower bound: stopped"
            break
        if bound is not None:
            lower = bound if lower is None else max(lower, bound)
        res["index"] = len(passes) - 1
        solved.append(res)
        tol = pass_rtol * abs(gam)
        if len(solved) > 1 and solved[-2]["gamma"] - gam <= tol or (
                lower is not None and gam - lower <= tol):
            passes[-1]["note"] = "converged"
            break
        coords = _rescaled(res, congruence, 1e-2)
    return {"passes": passes, "solved": solved, "lower": lower, "last": res}


def _select(solved: list[dict[str, Any]], pass_rtol: float,
            lower: float | None = None) -> tuple[dict[str, Any], float]:
    """The pass whose γ is reported, and the accuracy the passes suggest when no bound is
    certified: the lowest acceptable pass (:func:`_acceptable`; an "optimal_inaccurate"
    one only when a neighbouring acceptable pass confirms it to ``max(10·pass_rtol,
    1e-5)``), with ``max(|primal − dual|, change to its neighbours, distance down to the
    lowest unconfirmed acceptable pass, max(pass_rtol, 1e-6)·γ)``."""
    confirm_rtol = max(10.0 * pass_rtol, 1e-5)
    if lower is not None:  # a pass below a certified lower bound is not feasible
        solved = [r for r in solved if r["gamma"] >= lower - 1e-9 * abs(lower)] or solved

    def confirmed(j: int) -> bool:
        r = solved[j]
        if r["status"] == "optimal":
            return True
        return any(_acceptable(solved[k])
                   and abs(solved[k]["gamma"] - r["gamma"]) <= confirm_rtol * abs(r["gamma"])
                   for k in (j - 1, j + 1) if 0 <= k < len(solved))

    pool = [r for j, r in enumerate(solved) if _acceptable(r) and confirmed(j)]
    if not pool:
        pool = [r for r in solved if r["status"] == "optimal"] or [
            r for r in solved if _acceptable(r)]
    if not pool:
        return {}, math.inf
    best = min(pool, key=lambda r: r["gamma"])
    i = next(j for j, r in enumerate(solved) if r is best)
    change = max([abs(best["gamma"] - solved[j]["gamma"]) for j in (i - 1, i + 1)
                  if 0 <= j < len(solved)] + [0.0])
    below = [r["gamma"] for r in solved if _acceptable(r) and r["gamma"] < best["gamma"]]
    spread = best["gamma"] - min(below) if below else 0.0
    acc = max(_gap(best), change, spread, max(pass_rtol, 1e-6) * abs(best["gamma"]))
    return best, acc


def _gamma_opt(st: _Structure, *, eps: float, solver: str, options: dict, use_cache: bool,
               max_passes: int, pass_rtol: float) -> dict[str, Any]:
    """γ_opt by the limit form and rescaling passes, bracketed by certified bounds (see
    the module docstring and docs/lmi.md).

    Passes start from equilibrated coordinates (:func:`_equilibrate`) and rescale the
    variables and the blocks' slacks; when the certified bounds are not within 1e-5
    relative, a second run rescales the variables only. Each run's candidate is its last
    acceptable pass (:func:`_acceptable`), whose coordinates also give the upper bound;
    γ_opt is the candidate whose γ, clipped into ``[lower, upper]``, is nearest the
    middle of that interval, and the accuracy its distance to the farther bound (at least
    ``max(pass_rtol, 1e-6)·γ``). Without both bounds the passes' own estimate
    (:func:`_select`) is used, widened to any bound there is."""
    base = _equilibrate(st)
    base = (*base, _base_data(st, base))
    kw = dict(eps=eps, solver=solver, options=options, use_cache=use_cache)
    runs, lower, upper, ulogs = [], None, None, []
    for congruence in (True, False):
        run = _run_passes(st, base, congruence=congruence, max_passes=max_passes,
                          pass_rtol=pass_rtol, **kw)
        runs.append(run)
        if run["lower"] is not None:
            lower = run["lower"] if lower is None else max(lower, run["lower"])
        run["candidate"] = next((r for r in reversed(run["solved"]) if _acceptable(r)),
                                run["solved"][-1] if run["solved"] else None)
        run["upper"] = None
        if run["candidate"] is not None:
            u, ulog = _upper_bound(st, *run["candidate"]["coords"], run["candidate"], base,
                                   **kw)
            ulogs.append(ulog)
            run["upper"] = u
            if u is not None:
                upper = u if upper is None else min(upper, u)
        if lower is not None and upper is not None and upper - lower <= 1e-5 * abs(upper):
            break
    solved = [r for run in runs for r in run["solved"]]
    certified = lower is not None and upper is not None and lower <= upper * (1 + 1e-12)
    floor = max(pass_rtol, 1e-6)
    cands = [run for run in runs if run["candidate"] is not None]
    if certified and cands:
        # the candidate of the run whose own bracket is narrowest
        best = min(cands, key=lambda run: (run["upper"] if run["upper"] is not None
                                           else math.inf) - (run["lower"] if run["lower"]
                                                             is not None else -math.inf)
                   )["candidate"]
        gamma = min(max(best["gamma"], lower), upper)
        acc = max(upper - gamma, gamma - lower, floor * abs(gamma))
    else:
        best, acc = _select(solved, pass_rtol, lower)
        if not best and cands:
            # no pass the solver stands by: the last one, with an accuracy reaching down
            # to the lower bound (or to 0); the delivered controller bounds it from above
            best = cands[0]["candidate"]
            acc = best["gamma"] - (lower if lower is not None else 0.0)
        if not best:
            last = runs[0]["last"] or {"status": "solver_error", "report": {}}
            raise _status_error(last, "gamma_opt LMI", solver)
        gamma = best["gamma"] if lower is None else max(best["gamma"], lower)
        if lower is not None:
            acc = max(acc, gamma - lower)
        if upper is not None:
            acc = max(acc, upper - gamma)
    passes = []
    for run in runs:
        for r in run["solved"]:
            r["index"] += len(passes)
        passes += run["passes"]
    passes[best["index"]]["note"] = (passes[best["index"]].get("note", "") + " selected").strip()
    return {"gamma": gamma, "accuracy": acc, "passes": passes, "gap": _gap(best),
            "status": best["status"], "certified": certified, "runs": len(runs),
            "bounds": {"lower": lower, "upper": upper, "upper_log": ulogs}}


def _gamma_opt_scaled(b: PlantBlocks, st: _Structure, discrete: bool,
                      **kw) -> dict[str, Any]:
    """:func:`_gamma_opt`, repeated with ``z`` scaled by a power of two near ``1/γ``
    (``γ`` the certified lower bound, else γ_opt) when γ_opt lies outside [1e-2, 1e2] or
    its bounds are not certified: the ``−γI`` blocks are then of the size of the rest of
    the data (γ_opt 1.7e4 of an unstable plant: passes from 1.3e3 to 1.74e4 and no
    certified upper bound unscaled). The better result is kept (certified first, then
    the narrower bracket), in the units of the original ``z``."""
    g = _gamma_opt(st, **kw)
    ref = g["bounds"]["lower"] if g["bounds"]["lower"] else g["gamma"]
    if g["certified"] and 1e-2 <= abs(g["gamma"]) <= 1e2 or not ref or ref <= 0:
        return g
    zs = 2.0 ** round(-math.log2(ref))
    bz = PlantBlocks(b.A, b.B1, b.B2, zs * b.C1, b.C2, zs * b.D11, zs * b.D12, b.D21,
                     b.D22, b.dt)
    try:
        g2 = _gamma_opt(_structure(bz, discrete), **kw)
    except SolverError:
        return g
    bounds = {k: (v / zs if isinstance(v, float) else v) for k, v in g2["bounds"].items()}
    g2 = {**g2, "gamma": g2["gamma"] / zs, "accuracy": g2["accuracy"] / zs,
          "gap": g2["gap"] / zs, "bounds": bounds, "z_scale": zs,
          "passes": g["passes"] + g2["passes"]}
    width = {id(x): x["accuracy"] for x in (g, g2)}
    if (g2["certified"], -width[id(g2)]) > (g["certified"], -width[id(g)]):
        return g2
    return g


# ----------------------------------------------------------------------------------------
# the delivered controller: γ-homotopy from a generous level down to γ_b
# ----------------------------------------------------------------------------------------
def _affine(fun, nvar: int) -> tuple[np.ndarray, np.ndarray]:
    """``fun`` affine and symmetric-valued -> (constant, coefficients (nvar, m, m)).

    ``fun`` takes a batch of decision vectors ``X`` (shape ``(K, nvar)``) and returns the
    batch of matrices ``(K, m, m)``; it is evaluated once, at ``0`` and at the unit vectors.
    """
    out = fun(np.vstack([np.zeros((1, nvar)), np.eye(nvar)]))
    return out[0], out[1:] - out[0][None]


def _sym_from(x: np.ndarray, r: int) -> np.ndarray:
    """Symmetric r × r matrices from their upper-triangle entries (row by row); ``x`` is
    ``(..., r(r+1)/2)``, the result ``(..., r, r)``."""
    iu = _triu(r)
    M = np.zeros(x.shape[:-1] + (r, r))
    M[..., iu[0], iu[1]] = x
    M[..., iu[1], iu[0]] = x
    return M


def _bblock(rows: list[list[np.ndarray]], batch: int) -> np.ndarray:
    """``np.block`` for a batch: every block is ``(batch, r, c)`` or a constant ``(r, c)``."""
    def full(M):
        return np.broadcast_to(M, (batch,) + M.shape[-2:])
    return np.concatenate([np.concatenate([full(M) for M in row], axis=-1) for row in rows],
                          axis=-2)


def _solve_affine(blocks: list[tuple[np.ndarray, np.ndarray]], nvar: int, solver: str,
                  options: dict, use_cache: bool) -> dict[str, Any]:
    """minimise x[-1] s.t. each ``M0 + Σ x_k M_k ⪰ 0`` (through the compiled cache).

    A controller-stage solve that Clarabel does not finish with the true sparsity pattern
    of the data is retried once with the complete pattern (``input_sparse_dropzeros``
    False: another elimination order; it rescued MIMO elimination-route controller LMIs
    and the FI steps of nearly singular discrete plants, measured) — on small problems
    only (at most ``_PATTERN_RETRY_MAX_VARS`` variables): without sparsity the KKT
    factorisation of a large problem is prohibitively expensive (n = 48: > 15 min).
    """
    sizes = tuple(M0.shape[0] if M0.ndim == 2 else -M0.shape[0] for M0, _ in blocks)
    sdp, cached = _get_sdp(sizes, nvar, use_cache, solver)
    retry = (solver in (DIRECT_CLARABEL, "CLARABEL")
             and options.get("input_sparse_dropzeros", False)
             and nvar <= _PATTERN_RETRY_MAX_VARS)
    try:
        res = sdp.solve(blocks, solver, options)
    except SolverError:
        if not retry:
            raise
        res = {"x": None, "status": "solver_error"}
    if retry and (res["x"] is None or res["status"] not in _SOLVED):
        res = sdp.solve(blocks, solver, {**options, "input_sparse_dropzeros": False})
        res["pattern_retry"] = True
    if solver == DIRECT_CLARABEL and (res["x"] is None or res["status"] not in _SOLVED):
        for extra in ({"equilibrate_enable": not options.get("equilibrate_enable", True)},
                      {"static_regularization_constant": 1e-6}):
            again = sdp.solve(blocks, solver, {**options, **extra})
            if again["x"] is not None and again["status"] in _SOLVED:
                res = {**again, "retry_options": extra}
                break
    res["cached"] = cached
    return res


def _fi_step(b: PlantBlocks, gamma: float, G: np.ndarray, rho: float, discrete: bool, *,
             eps: float, solver: str, options: dict, use_cache: bool) -> dict[str, Any]:
    """Full-information LMI ``u = F x + L w`` at γ in coordinates ``x = G x̂``.

    Variables R̂ (Lyapunov, dual form), Ŵ = F̂ R̂, L and τ; minimise τ with
    ``‖[Ŵ, L]‖₂ ≤ τ`` and the trust region ``R̂ ⪰ ρ I`` (so ``‖F̂‖ ≤ τ/ρ``: a bound on
    the state-feedback gain in the current coordinates).
    """
    h = _similar(b, G)
    n, nw, nu, nz = h.n, h.nw, h.nu, h.nz
    nR = n * (n + 1) // 2
    nW, nL = nu * n, nu * nw
    nvar = nR + nW + nL + 1

    def unpack(x):  # x: (K, nvar) -> batches of R, W, L, t
        k = x.shape[0]
        return (_sym_from(x[:, :nR], n), x[:, nR:nR + nW].reshape(k, nu, n),
                x[:, nR + nW:nR + nW + nL].reshape(k, nu, nw), x[:, -1])

    def T(M):
        return M.transpose(0, 2, 1)

    def brl(x):
        R, W, L, _ = unpack(x)
        k = x.shape[0]
        AR = h.A @ R + h.B2 @ W
        CR = h.C1 @ R + h.D12 @ W
        Bc = h.B1 + h.B2 @ L
        Dc = h.D11 + h.D12 @ L
        gw, gz = gamma * np.eye(nw), gamma * np.eye(nz)
        if discrete:
            Z = np.zeros
            M = _bblock([[-R, AR, Bc, Z((n, nz))],
                         [T(AR), -R, Z((n, nw)), T(CR)],
                         [T(Bc), Z((nw, n)), -gw, T(Dc)],
                         [Z((nz, n)), CR, Dc, -gz]], k)
        else:
            M = _bblock([[AR + T(AR), T(CR), Bc],
                         [CR, -gz, Dc],
                         [T(Bc), T(Dc), -gw]], k)
        return -M

    def trust(x):
        return unpack(x)[0] - rho * np.eye(n)

    def norm(x):
        _, W, L, t = unpack(x)
        WL = np.concatenate([W, L], axis=-1)
        tI = t[:, None, None]
        return _bblock([[tI * np.eye(nu), WL], [T(WL), tI * np.eye(n + nw)]], x.shape[0])

    M0, Mk = _affine(brl, nvar)
    if nu == 1:
        # one control: ‖[Ŵ, L]‖₂ is the Euclidean norm of a row, a second-order cone
        # (same optimum as the PSD block below, a cone of n + nw + 1 entries instead of
        # (n + nw + 1)(n + nw + 2)/2 in Clarabel's KKT system)
        def soc(x):
            _, W, L, t = unpack(x)
            return np.concatenate([t[:, None], W[:, 0, :], L[:, 0, :]], axis=1)

        out = soc(np.vstack([np.zeros((1, nvar)), np.eye(nvar)]))
        nb = (out[0], out[1:] - out[0][None])
    else:
        nb = _affine(norm, nvar)
    blocks = [(M0 - _margin(eps, M0) * np.eye(M0.shape[0]), Mk), _affine(trust, nvar), nb]
    res = _solve_affine(blocks, nvar, solver, options, use_cache)
    if res["x"] is not None:
        R, W, L, t = (v[0] for v in unpack(res["x"][None]))
        F = np.linalg.solve(R, W.T).T  # F̂ = Ŵ R̂^{-1}
        res.update(R=G @ R @ G.T, F=F @ np.linalg.inv(G), L=L, tau=float(t), Rhat=R)
    return res


def _df_controller(b: PlantBlocks, F: np.ndarray, L: np.ndarray):
    """Full-information gains + exact disturbance estimate (D21 invertible).

    ``ŵ = D21⁻¹ (y − C2 x̂)``, ``u = F x̂ + L ŵ``, ``x̂⁺ = A x̂ + B1 ŵ + B2 u``: the estimation
    error obeys ``e⁺ = (A − B1 D21⁻¹ C2) e`` (stable, not excited by w), so the closed loop
    equals the full-information one.
    """
    D21i = np.linalg.inv(b.D21)
    CK = F - L @ D21i @ b.C2
    AK = b.A - b.B1 @ D21i @ b.C2 + b.B2 @ CK
    BK = (b.B1 + b.B2 @ L) @ D21i
    DK = L @ D21i
    return AK, BK, CK, DK


def _balancing(R: np.ndarray, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """T with ``T⁻¹ R T⁻ᵀ = Tᵀ S T = Σ = diag(σ)``, σ² the eigenvalues of R S."""
    Lr = np.linalg.cholesky(_sym(R))
    w, V = np.linalg.eigh(_sym(Lr.T @ S @ Lr))
    w = np.maximum(w, 1e-300)
    return Lr @ V * w[None, :] ** -0.25, np.sqrt(w)


def _rs_step(b: PlantBlocks, gamma: float, G: np.ndarray, kappa: float, discrete: bool, *,
             trace_bound: float | None, eps: float, solver: str, options: dict,
             use_cache: bool) -> dict[str, Any]:
    """(R, S) at γ in coordinates ``x = G x̂`` with ``[[R̂, κI], [κI, Ŝ]] ⪰ 0``.

    ``trace_bound=None``: minimise ``tr R̂ + tr Ŝ``. Otherwise maximise the margin ``t`` of
    both LMIs (``⪯ −t·I``) subject to ``tr R̂ + tr Ŝ ≤ trace_bound``. The minimum-trace
    solution alone sits on the boundary of the Lyapunov (state) part of the LMIs, which no
    slack in γ relaxes, and leaves the controller LMI numerically infeasible; the second
    solve moves into the interior at bounded size. The returned coordinates balance the
    solution (``R̂ = Ŝ = Σ``).
    """
    h = _similar(b, G)
    n = h.n
    R0, _ = _lmi_level0(h, discrete, "R")
    S0, _ = _lmi_level0(h, discrete, "S")
    E = _basis_mats(n)
    nb = len(E)
    nvar = 2 * nb + 1
    margin_mode = trace_bound is not None
    blocks = []
    for off, lmi in ((0, R0), (nb, S0)):
        m = lmi.m
        Gk = np.zeros((nvar, m, m))
        Gk[off:off + nb] = -lmi.coefficients(E)
        c0 = lmi.Psi_c + gamma * lmi.Psi_g
        if margin_mode:  # −LMI + u·I ⪰ 0, minimise u = −t
            Gk[-1] = np.eye(m)
            blocks.append((-c0, Gk))
        else:
            blocks.append((-c0 - _margin(eps, c0) * np.eye(m), Gk))
    Ck = np.zeros((nvar, 2 * n, 2 * n))
    Ck[:nb, :n, :n] = E
    Ck[nb:2 * nb, n:, n:] = E
    C0 = np.zeros((2 * n, 2 * n))
    C0[:n, n:] = kappa * np.eye(n)
    C0[n:, :n] = kappa * np.eye(n)
    blocks.append((C0, Ck))
    tk = np.zeros((nvar, 1, 1))
    diag = np.array([1.0 if i == j else 0.0 for i, j in _basis_pairs(n)])
    tk[:nb, 0, 0] = -diag
    tk[nb:2 * nb, 0, 0] = -diag
    if margin_mode:  # trace_bound − tr R̂ − tr Ŝ ≥ 0
        blocks.append((np.full((1, 1), float(trace_bound)), tk))
    else:            # t − tr R̂ − tr Ŝ ≥ 0, minimise t
        tk[-1, 0, 0] = 1.0
        blocks.append((np.zeros((1, 1)), tk))
    res = _solve_affine(blocks, nvar, solver, options, use_cache)
    if res["x"] is not None:
        x = res["x"]
        Rh = np.einsum("k,kij->ij", x[:nb], E)
        Sh = np.einsum("k,kij->ij", x[nb:2 * nb], E)
        try:
            T, sig = _balancing(Rh, Sh)
        except np.linalg.LinAlgError:
            res["x"] = None
            res["status"] = "not positive definite"
            return res
        res.update(Rhat=Rh, Shat=Sh, G=G @ T, sigma=sig, trace=float(np.trace(Rh) + np.trace(Sh)),
                   lmi_margin=-float(x[-1]) if margin_mode else None)
    return res


def _controller_lmi(b: PlantBlocks, X: np.ndarray, k: int, gamma: float, discrete: bool,
                    *, eps: float, solver: str, options: dict, use_cache: bool):
    """Minimum-norm Ω = [[AK, BK], [CK, DK]] with the closed-loop BRL at Lyapunov X, γ.

    Plant with D22 = 0. Closed loop: A_cl = A0 + B̃ Ω C̃, B_cl = B0 + B̃ Ω D̃21,
    C_cl = C0 + D̃12 Ω C̃, D_cl = D11 + D̃12 Ω D̃21.
    """
    n, nw, nu, nz, ny = b.n, b.nw, b.nu, b.nz, b.ny
    nc = n + k
    A0 = sla.block_diag(b.A, np.zeros((k, k)))
    B0 = np.vstack([b.B1, np.zeros((k, nw))])
    C0 = np.hstack([b.C1, np.zeros((nz, k))])
    Bt = np.block([[np.zeros((n, k)), b.B2], [np.eye(k), np.zeros((k, nu))]])
    Ct = np.block([[np.zeros((k, n)), np.eye(k)], [b.C2, np.zeros((ny, k))]])
    D12t = np.hstack([np.zeros((nz, k)), b.D12])
    D21t = np.vstack([np.zeros((k, nw)), b.D21])
    p, q = k + nu, k + ny
    if discrete:
        # [[-X^{-1}, A_cl, B_cl, 0], [A_clᵀ, -X, 0, C_clᵀ], [B_clᵀ, 0, -γI, D_clᵀ],
        #  [0, C_cl, D_cl, -γI]] ⪯ -δ I
        m = 2 * nc + nw + nz
        Xi = np.linalg.inv(X)
        Psi = np.zeros((m, m))
        i1, i2, i3 = nc, 2 * nc, 2 * nc + nw
        Psi[:i1, :i1] = -_sym(Xi)
        Psi[:i1, i1:i2] = A0
        Psi[:i1, i2:i3] = B0
        Psi[i1:i2, i1:i2] = -X
        Psi[i1:i2, i3:] = C0.T
        Psi[i2:i3, i2:i3] = -gamma * np.eye(nw)
        Psi[i2:i3, i3:] = b.D11.T
        Psi[i3:, i3:] = -gamma * np.eye(nz)
        Psi = np.triu(Psi) + np.triu(Psi, 1).T
        P = np.hstack([Bt.T, np.zeros((p, nc)), np.zeros((p, nw)), D12t.T])
        Q = np.hstack([np.zeros((q, nc)), Ct, D21t, np.zeros((q, nz))])
    else:
        m = nc + nw + nz
        Psi = np.zeros((m, m))
        Psi[:nc, :nc] = A0.T @ X + X @ A0
        Psi[:nc, nc:nc + nw] = X @ B0
        Psi[:nc, nc + nw:] = C0.T
        Psi[nc:nc + nw, nc:nc + nw] = -gamma * np.eye(nw)
        Psi[nc:nc + nw, nc + nw:] = b.D11.T
        Psi[nc + nw:, nc + nw:] = -gamma * np.eye(nz)
        Psi = np.triu(Psi) + np.triu(Psi, 1).T
        P = np.hstack([Bt.T @ X, np.zeros((p, nw)), D12t.T])
        Q = np.hstack([Ct, D21t, np.zeros((q, nz))])
    nom = p * q
    nvar = nom + 1
    # coefficient of Ω_ij (row-major index i*q + j): Pᵀ e_i e_jᵀ Q + its transpose
    Fk = np.einsum("ia,jb->ijab", P, Q).reshape(nom, m, m)
    Fk = Fk + Fk.transpose(0, 2, 1)
    G1 = np.zeros((nvar, m, m))
    G1[:nom] = -Fk
    # ‖Ω‖₂ ≤ τ  ⇔  [[τ I_p, Ω], [Ωᵀ, τ I_q]] ⪰ 0
    G2 = np.zeros((nvar, p + q, p + q))
    idx = np.arange(nom)
    G2[idx, idx // q, p + idx % q] = 1.0
    G2[idx, p + idx % q, idx // q] = 1.0
    G2[-1] = np.eye(p + q)
    res = _solve_affine([(-Psi - _margin(eps, Psi) * np.eye(m), G1),
                         (np.zeros((p + q, p + q)), G2)], nvar, solver, options, use_cache)
    if res["x"] is not None:
        Om = res["x"][:nom].reshape(p, q)
        res.update(AK=Om[:k, :k], BK=Om[:k, k:], CK=Om[k:, :k], DK=Om[k:, k:],
                   tau=float(res["x"][-1]))
    return res


def _rs_controller(b: PlantBlocks, G: np.ndarray, sigma: np.ndarray, gamma: float,
                   discrete: bool, tol: float, **kw) -> dict[str, Any]:
    """Controller from balanced (R, S) = (Σ, Σ) in coordinates x = G x̂.

    Closed-loop Lyapunov matrix ``[[Σ, N], [Nᵀ, M]]`` with ``N = diag(√(d_i m_i))``,
    ``d_i = σ_i − 1/σ_i`` (the eigenvalues of S − R⁻¹ here) and ``M = diag(σ_i)``, which
    makes each 2 × 2 block ``[[σ, √(σ² − 1)], [√(σ² − 1), σ]]`` (condition ≈ 4σ², the best
    possible given R and S). Modes with ``d_i ≤ tol·max(1, max d)`` are dropped (σ is
    dimensionless in balanced coordinates, so the test is absolute for small d): the
    controller order is the number kept.
    """
    h = _similar(b, G)
    d = sigma - 1.0 / sigma
    dmax = float(np.max(d)) if d.size else 0.0
    keep = d > tol * max(dmax, 1.0)
    k = int(np.sum(keep))
    m = sigma[keep]
    N = np.zeros((h.n, k))
    N[np.where(keep)[0], np.arange(k)] = np.sqrt(d[keep] * m)
    X = np.block([[np.diag(sigma), N], [N.T, np.diag(m)]])
    res = _controller_lmi(h, X, k, gamma, discrete, **kw)
    res["order"] = k
    res["cond_lyapunov"] = _cond_psd(X)
    return res


def _map_back(AK, BK, CK, DK, D22s: np.ndarray, sc: _Scaling, dt):
    """Controller of the scaled D22 = 0 plant -> controller of the original plant."""
    k = AK.shape[0]
    ncon, nmeas = DK.shape
    if np.any(D22s):
        # u = K̃ (y − D22 u)  =>  K = K̃ (I + D22 K̃)^{-1}
        E = np.eye(ncon) + DK @ D22s
        if np.linalg.cond(E) > 1e10:
            raise SystemError_("ill-posed loop: I + DK·D22 is (nearly) singular")
        Ei = np.linalg.inv(E)
        AK = AK - BK @ D22s @ Ei @ CK
        BK = BK - BK @ D22s @ Ei @ DK
        CK = Ei @ CK
        DK = Ei @ DK
    Su, Sy = sc.su, sc.sy
    return statespace(AK, BK * Sy[None, :], Su[:, None] * CK.reshape(ncon, k),
                      Su[:, None] * DK * Sy[None, :], dt)


def _transpose(b: PlantBlocks) -> PlantBlocks:
    """The dual plant (w ↔ z, u ↔ y roles swapped); ‖lft(Pᵀ, Kᵀ)‖ = ‖lft(P, K)‖."""
    return PlantBlocks(b.A.T, b.C1.T, b.C2.T, b.B1.T, b.B2.T, b.D11.T, b.D21.T, b.D12.T,
                       b.D22.T, b.dt)


def _homotopy(step, gamma_opt: float, gamma_b: float, *, e0: float | None = None,
              ratio: float = 0.1, max_steps: int = 24, max_first_failures: int = 6,
              confirm=None) -> tuple[dict[str, Any] | None, list[dict[str, Any]]]:
    """Walk γ = (1 + e)·γ_opt from ``e0`` down to the target ``γ_b``.

    ``step(γ)`` returns ``(verified result or None, reason of a failure)``. ``e0`` defaults
    to the target's ``e`` divided by ``ratio`` (at most 1): one solve well inside the
    feasible set,
    whose solution gives the coordinates (and the trust region) of the next one.

    While no level has been reached, each failure moves 4× further from γ_opt (at most
    ``max_first_failures`` times). After the first success the next level is
    ``e·r`` (``r = ratio`` at first); a failure retries from the last success with ``r``
    square-rooted (a shorter step) — or, when that would repeat the failed level, the
    geometric midpoint between it and the last success — and a success squares ``r`` back
    (down to ``ratio``). The walk stops at the target, when ``r`` exceeds 0.95, or after
    ``max_steps`` solves.

    ``confirm(out)``, if given, is asked before the walk retries from a level reached
    provisionally (``step`` may accept intermediate levels on a cheap check): a level it
    rejects is marked failed in the log and the walk steps back to the one before.
    """
    target = gamma_b / gamma_opt - 1.0 if gamma_opt > 0 else 0.0
    if e0 is None:
        e0 = min(1.0, target / ratio) if target > 0 else 1.0
    e_ok = None
    e = max(e0, target)
    r = ratio
    best = None
    first_failures = 0
    log: list[dict[str, Any]] = []
    stack: list[tuple[float, dict[str, Any], int]] = []  # levels reached: (e, out, log index)
    for _ in range(max_steps):
        g = gamma_opt * (1.0 + e) if e > target else gamma_b
        out, reason = step(g)
        log.append({"gamma": g, "ok": out is not None,
                    **({"reason": reason} if out is None
                       else {"gamma_verified": out["gamma_verified"]})})
        if out is not None:
            best, e_ok = out, e
            stack.append((e, out, len(log) - 1))
            if e <= target:
                break
            r = max(ratio, r * r)
            e = max(target, e_ok * r)
            continue
        e_failed = e
        if confirm is not None and stack:
            while stack and not confirm(stack[-1][1]):
                e_rej, _, k = stack.pop()
                log[k]["ok"] = False
                log[k]["reason"] = ("verification failed when the walk had to step back "
                                    "to this level")
                e_failed = max(e_failed, e_rej)
            if stack:
                e_ok, best = stack[-1][0], stack[-1][1]
            else:  # every level reached so far is rejected: start further out
                e_ok, best = None, None
                e = e_failed
        if e_ok is None:
            # no level reached yet: 4× further from γ_opt (in the coordinates the failed
            # solve left), at most ``max_first_failures`` times
            first_failures += 1
            if first_failures > max_first_failures:
                break
            e = 4.0 * e if e > 0 else 0.01
            continue
        r = math.sqrt(r)
        e = max(target, e_ok * r)
        if e <= e_failed * (1 + 1e-12):  # would repeat the failed level
            e = math.sqrt(e_ok * e_failed) if e_failed > 0 else 0.5 * e_ok
            r = e / e_ok
        if r > 0.95:
            break
    return best, log


# ----------------------------------------------------------------------------------------
# public API
# ----------------------------------------------------------------------------------------
class LmiSynthesizer:
    """LMI H∞ synthesis for plants of one shape, reusing compiled cvxpy problems.

    Parameters
    ----------
    n, nw, nu, nz, ny : int
        Number of states, exogenous inputs ``w``, controls ``u``, performance outputs ``z``
        and measurements ``y``.
    dt_kind : {"continuous", "discrete"}
    solver : str
        Any installed cvxpy solver with semidefinite cones (:func:`sdp_solvers`);
        ``"CLARABEL"`` by default.
    solver_options : dict, optional
        Passed to the solver (defaults: ``_DEFAULT_OPTIONS``).
    backoff, gamma, scale, reduced_order_tol, eps, coupling_margin, max_passes, pass_rtol
        See :func:`hinfsyn_lmi`.

    Notes
    -----
    The compiled problems live in a module-level LRU cache keyed by the LMI sizes, which
    depend on the dimensions and on the ranks of ``[B2ᵀ D12ᵀ]`` and ``[C2 D21]``; plants of
    the same structure re-solve without canonicalisation (``info["compile_time"]`` then
    only holds the parameter substitution).
    """

    def __init__(self, n: int, nw: int, nu: int, nz: int, ny: int,
                 dt_kind: str = "continuous", *, solver: str = DEFAULT_SOLVER,
                 solver_options: dict[str, Any] | None = None, backoff: float = 0.01,
                 gamma: float | None = None, scale: bool = True,
                 reduced_order_tol: float = 1e-6, eps: float | None = None,
                 coupling_margin: float = 0.0, max_passes: int = 8,
                 pass_rtol: float = 1e-6, use_cache: bool = True, interface: str = "direct",
                 discrete_route: str = "bilinear"):
        if dt_kind not in ("continuous", "discrete"):
            raise SystemError_(f"dt_kind must be 'continuous' or 'discrete', got {dt_kind!r}")
        self.dims = (int(n), int(nw), int(nu), int(nz), int(ny))
        self.dt_kind = dt_kind
        self.solver = _check_solver(solver)
        opts = dict(_DEFAULT_OPTIONS.get(self.solver, {}))
        opts.update(solver_options or {})
        self.solver_options = opts
        self._user_options = dict(solver_options or {})
        if interface not in ("direct", "cvxpy"):
            raise LmiGimcError(f"interface must be 'direct' or 'cvxpy', got {interface!r}")
        #: "direct" (Clarabel only): the conic data go to Clarabel without cvxpy
        self.interface = interface if self.solver == "CLARABEL" else "cvxpy"
        self._solver_key = DIRECT_CLARABEL if self.interface == "direct" else self.solver
        if not (isinstance(backoff, int | float) and backoff >= 0 and math.isfinite(backoff)):
            raise LmiGimcError(f"backoff must be a finite number >= 0, got {backoff!r}")
        if gamma is not None and not (isinstance(gamma, int | float) and gamma > 0
                                      and math.isfinite(gamma)):
            raise LmiGimcError(f"gamma must be a finite number > 0 or None, got {gamma!r}")
        self.backoff = float(backoff)
        self.gamma = None if gamma is None else float(gamma)
        self.scale = bool(scale)
        self.reduced_order_tol = float(reduced_order_tol)
        self.eps = 1e-9 if eps is None else float(eps)
        self.kappa = 1.0 + float(coupling_margin)
        self.max_passes = int(max_passes)
        self.pass_rtol = float(pass_rtol)
        self.use_cache = bool(use_cache)
        if discrete_route not in ("bilinear", "direct"):
            raise LmiGimcError(f"discrete_route must be 'bilinear' or 'direct', got "
                               f"{discrete_route!r}")
        self.discrete_route = discrete_route
        #: the options again, for the continuous synthesizer of the bilinear route
        self._kwargs = dict(solver=solver, solver_options=solver_options, backoff=backoff,
                            gamma=gamma, scale=scale, reduced_order_tol=reduced_order_tol,
                            eps=eps, coupling_margin=coupling_margin,
                            max_passes=max_passes, pass_rtol=pass_rtol,
                            use_cache=use_cache, interface=interface)

    @classmethod
    def for_plant(cls, P, nmeas: int, ncon: int, **options) -> LmiSynthesizer:
        """A synthesizer with the shape of the generalized plant ``P``."""
        b = partition(P, nmeas, ncon)
        kind = "continuous" if is_continuous(P) else "discrete"
        return cls(b.n, b.nw, b.nu, b.nz, b.ny, kind, **options)

    # ------------------------------------------------------------------------------------
    def solve(self, P, nmeas: int | None = None, ncon: int | None = None) -> Design:
        """Design an H∞ controller for ``P`` (see :func:`hinfsyn_lmi`)."""
        n, nw, nu, nz, ny = self.dims
        nmeas = ny if nmeas is None else int(nmeas)
        ncon = nu if ncon is None else int(ncon)
        P = as_statespace(P, name="P")
        b0 = partition(P, nmeas, ncon)
        dims = (b0.n, b0.nw, b0.nu, b0.nz, b0.ny)
        if dims != self.dims:
            raise SystemError_(f"plant dimensions (n, nw, nu, nz, ny) = {dims} differ from "
                               f"the synthesizer's {self.dims}")
        discrete = not is_continuous(P)
        if discrete != (self.dt_kind == "discrete"):
            raise SystemError_(f"plant is {'discrete' if discrete else 'continuous'}-time; "
                               f"the synthesizer is {self.dt_kind}")
        if not (np.all(np.isfinite(P.A)) and np.all(np.isfinite(P.B))
                and np.all(np.isfinite(P.C)) and np.all(np.isfinite(P.D))):
            raise SystemError_("plant matrices contain NaN or inf")
        # discrete time: modes within 1e-12 of the unit circle count as on it (the default
        # 1e-9 refuses ZOH/Tustin plants whose slow weight poles lie at z = 1 − 4e-10)
        failed = [a for a in check_assumptions(P, nmeas, ncon, only_needed_by_all=True,
                                               rtol=1e-12 if discrete else 1e-9)
                  if not a.holds]
        if failed:
            raise AssumptionError(
                "no controller can stabilise this plant: "
                + "; ".join(str(a) for a in failed), failed)
        if discrete and self.discrete_route == "bilinear":
            design = self._solve_bilinear(P, nmeas, ncon)
            if design is not None:
                return design
        try:
            return self._solve_direct(P, b0, nmeas, ncon, discrete)
        except SolverError as err:
            if err.status != "reconstruction_failed" or not err.details.get("w_split"):
                raise
            return self._solve_direct(P, b0, nmeas, ncon, discrete, w_split=False)

    def _solve_bilinear(self, P, nmeas: int, ncon: int) -> Design | None:
        """A discrete ``P`` through its Tustin continuous equivalent (:mod:`lmi_gimc.bilinear`,
        ``α = 2/dt``: the same closed-loop H∞ norms, so the same γ_opt); the continuous
        controller is mapped back and verified on ``P``. None when a map or the continuous
        design fails, or the mapped controller does not verify (the discrete LMIs are
        used then); an explicit ``gamma`` below the optimum raises as usual."""
        alpha = tustin_alpha(P.dt)
        try:
            Pc = bilinear_to_continuous(P, alpha)
            dc = LmiSynthesizer.for_plant(Pc, nmeas, ncon, **self._kwargs).solve(
                Pc, nmeas, ncon)
            Kd = bilinear_to_discrete(dc.controller, P.dt, alpha)
        except InfeasibleError:
            raise
        except (SolverError, SystemError_, AssumptionError, np.linalg.LinAlgError):
            return None
        info = {**dc.info, "discrete_route": "bilinear", "tustin_alpha": alpha}
        design = Design.from_controller(
            "lmi", P, nmeas, ncon, Kd, gamma_opt=dc.gamma_opt,
            gamma_opt_accuracy=dc.gamma_opt_accuracy, gamma_target=dc.gamma_target,
            info=info, certificate=dc.certificate)
        if not design.verified:
            return None
        design.info["fastest_controller_pole"] = design.fastest_controller_pole
        return design

    def _solve_direct(self, P, b0: PlantBlocks, nmeas: int, ncon: int, discrete: bool,
                      w_split: bool = True) -> Design:
        """The LMI design on ``P`` itself (continuous or discrete LMIs); ``w_split``: the
        controller stage of the elimination route scales z and w by 1/√γ_opt each
        (else z by 1/γ_opt)."""
        n = b0.n
        t_start = time.perf_counter()
        b, sc = _scale_plant(b0, self.scale)
        D22s = b.D22
        b = PlantBlocks(b.A, b.B1, b.B2, b.C1, b.C2, b.D11, b.D12, b.D21,
                        np.zeros_like(b.D22), b.dt)
        st = _structure(b, discrete)
        common = dict(solver=self._solver_key, options=self.solver_options,
                      use_cache=self.use_cache)
        # γ_opt is an infimum: its LMIs are solved non-strictly (margin 0). A margin of even
        # 1e-9·‖data‖ moves γ_opt by 1e-3 relative on the Tustin-discretised seed problem
        # (the critical eigenvalue direction has tiny coefficients); strictness is needed
        # only for the controller, whose LMIs have their own margins and slack
        g_kw = dict(eps=0.0, max_passes=self.max_passes, pass_rtol=self.pass_rtol)
        retry: dict[str, Any] | None = None
        try:
            g = _gamma_opt_scaled(b, st, discrete, **g_kw, **common)
        except InfeasibleError:
            raise
        except SolverError as err:
            if self.solver != "CLARABEL" or err.status == "degenerate":
                raise
            # one retry with looser stopping tolerances (1e-7 instead of Clarabel's 1e-8)
            # and more iterations: a pass that stalled ("AlmostSolved" with a duality gap
            # above the acceptance threshold, or the iteration limit) usually ends
            # "optimal" then; the accuracy stated is still the measured primal-dual gap
            opts = dict(self.solver_options)
            opts.update(_RETRY_OPTIONS)
            opts["max_iter"] = max(int(self.solver_options.get("max_iter", 400)) * 2,
                                   _RETRY_OPTIONS["max_iter"])
            retry = {"first_error": str(err), "first_status": err.status, "options": opts}
            g = _gamma_opt_scaled(b, st, discrete, **g_kw, **{**common, "options": opts})
            # the controller stage faces the same numerics: it uses the retry options too
            common["options"] = opts
        gamma_opt = g["gamma"]
        if self.gamma is not None:
            gamma_b = self.gamma
            if gamma_b < gamma_opt - g["accuracy"]:
                raise InfeasibleError(
                    f"gamma={gamma_b:.6g} is below the optimum gamma_opt={gamma_opt:.6g} "
                    f"(accuracy {g['accuracy']:.2g}): no controller achieves it",
                    status="infeasible", details={"gamma_opt": gamma_opt},
                    hint=f"gamma >= {gamma_opt * (1 + self.backoff):.6g}, or gamma=None")
        else:
            gamma_b = (1.0 + self.backoff) * gamma_opt
        route = "df" if st.S.infinite else ("oe" if st.R.infinite else "rs")
        stages: list[dict[str, Any]] = [dict(p) for p in g["passes"]]
        kw = dict(eps=self.eps, **common)
        fi_kw = kw
        if (route in ("df", "oe") and (st.R.levels or st.S.levels)
                and self.solver == "CLARABEL"
                and "input_sparse_dropzeros" not in self._user_options):
            # Full-information steps of a singular problem (gains ~1e4-1e5 at 1 % backoff
            # on the seed) keep the complete sparsity pattern: with the true pattern,
            # Clarabel's LDLᵀ (another elimination order) returned FI solutions whose
            # controllers missed the level by 0.2-1 % and the seed fell back to 2.4 %
            # backoff (measured); with the complete pattern all three steps verify
            fi_kw = dict(kw, options={**kw["options"], "input_sparse_dropzeros": False})
        # z is scaled by 1/γ_opt for the reconstruction (γ_opt -> 1: the LMIs are then
        # homogeneous in size whatever the units of z); the levels scale the same way
        # (an infimum at 0 within its accuracy gives no unit: 0.1·σ̄(D11) then, which
        # reached 2.6e-6 on a Tustin plant whose infimum 0 needs unbounded gain, where
        # 1/γ_opt = 1e10 made every FI step infeasible)
        g_ref = gamma_opt
        if gamma_opt <= g["accuracy"] or gamma_opt <= 1e-6 * _spectral(b.D11):
            g_ref = max(gamma_opt, 0.1 * _spectral(b.D11))
        zs = 1.0 / g_ref if g_ref > 0 else 1.0
        # an infimum far below that scale: the homotopy may climb that far from it
        climbs = 6 + (math.ceil(math.log(g_ref / gamma_opt, 4.0)) if 0 < gamma_opt < g_ref
                      else 0)
        # the elimination route with γ_opt > 1 splits the scaling between z and w
        # (1/√γ_opt each: an unstable plant at γ_opt 271 reached its level only so);
        # the other scaling is the fallback (see solve)
        sw = 1.0
        if w_split and route == "rs" and zs < 1.0:
            sw = math.sqrt(zs)
            zs = sw
        b = PlantBlocks(b.A, sw * b.B1, b.B2, zs * b.C1, b.C2, zs * sw * b.D11, zs * b.D12,
                        sw * b.D21, b.D22, b.dt)
        zs = zs * sw
        bd = _transpose(b) if route == "oe" else b
        # first trust region R̂ ⪰ 1e-6·I (balanced coordinates, γ_opt scaled to 1); then
        # R̂ ⪰ 1e-2·I in the coordinates of the previous solution (R may shrink 100×/step)
        state: dict[str, Any] = {"G": np.eye(n), "rho": 1e-6}

        successes: list[dict[str, Any]] = []

        def verified(out) -> bool:
            """Verify ``out`` (closed loop stable, exact norm ≤ its level) once."""
            if out["K"] is None:  # the controller of the original plant, built when needed
                try:
                    out["K"] = _map_back(*out["raw"], D22s, sc, P.dt)
                except SystemError_ as err:
                    state["reason"] = f"SystemError_: {err}"
                    return False
            if out["verification"] is None:
                v = verify_controller(P, out["K"], nmeas, ncon)
                out["verification"] = v
                out["gamma_verified"] = v["gamma"]
            why = failure(out)
            if why:
                state["reason"] = why
                return False
            return True

        def failure(out) -> str | None:
            """Why a verified ``out`` misses its level (None: stable, norm ≤ level)."""
            v, gam = out["verification"], out["gamma_target"]
            if v["stable"] and v["gamma"] <= gam * (1 + 1e-6):
                return None
            return f"verification: stable={v['stable']}, norm/target={v['gamma'] / gam:.8g}"

        def accept(AK, BK, CK, DK, gam, extra):
            if route == "oe":
                AK, BK, CK, DK = AK.T, CK.T, BK.T, DK.T
            out = {"K": None, "raw": (AK, BK, CK, DK), "gamma_target": gam,
                   "gamma_verified": None, "verification": None, **extra}
            if gam > gamma_b * (1 + 1e-12) and not state.get("eager"):
                # an intermediate level: only its coordinates are used by the next step,
                # so it is checked for closed-loop stability now and verified in full
                # only if it has to be delivered (a later level failed)
                # (on the scaled design plant, D22 = 0: the same closed-loop eigenvalues
                # as lft(P, K), without building it)
                # (the criterion of systems.stability_margin: max Re λ < 0, |λ| < 1)
                Acl = np.block([[b.A + b.B2 @ DK @ b.C2, b.B2 @ CK], [BK @ b.C2, AK]])
                lam = np.linalg.eigvals(Acl)
                if not (np.max(np.abs(lam)) < 1 if discrete else np.max(lam.real) < 0):
                    state["reason"] = "verification: closed loop unstable"
                    return None
            elif not verified(out):
                return None
            successes.append(out)
            return out

        def step(gam):
            # design inside the level, by 5 % of its distance to γ_opt (at least 1e-4
            # relative), so that the solver's feasibility tolerance cannot push the
            # verified norm above it: the min-gain solutions sit on the boundary of the
            # BRL, and at the gains of a singular problem (~1e4-5e4 rad/s) a residual of
            # 1e-8 became 6e-5..3e-4 of norm (seed, 1 % backoff, measured), more than 1e-4
            gd = min(gam * (1 - 1e-4), gamma_opt + (1 - _INNER) * (gam - gamma_opt)) * zs
            try:
                if route in ("df", "oe"):
                    res = _fi_step(bd, gd, state["G"], state["rho"], discrete, **fi_kw)
                    stages.append(res)
                    if (res["x"] is None or res["status"] not in _SOLVED) and not successes:
                        # no level reached yet: the first trust region R̂ ⪰ 1e-6·I can
                        # exclude the tiny R of fast modes (a weight pole at 1e4 rad/s)
                        res = _fi_step(bd, gd, state["G"], 1e-12, discrete, **fi_kw)
                        stages.append(res)
                        if res["x"] is not None and res["status"] in _SOLVED:
                            state["rho"] = 1e-12
                    if res["x"] is None or res["status"] not in _SOLVED:
                        state["reason"] = f"full-information LMI: {res['status']}"
                        return None
                    out = accept(*_df_controller(bd, res["F"], res["L"]), gam,
                                 {"R": res["R"], "order": n, "cond_R": _cond_psd(res["R"]),
                                  "gain_bound": res["tau"] / state["rho"],
                                  "status": res["status"]})
                    if out is not None:
                        state["G"] = _sqrt_factor(res["R"])
                        state["rho"] = 1e-2  # trust region: R may shrink 100× per step
                    return out
                # (R, S) at the midpoint between γ_opt and the level: the controller LMI at
                # the level then has the other half as slack (its −γI blocks), however
                # close the trace objective pushes R and S to the boundary of their LMIs
                gmid = gamma_opt * zs + 0.5 * (gd - gamma_opt * zs)
                res = _rs_step(b, gmid, state["G"], self.kappa, discrete, trace_bound=None,
                               **kw)
                stages.append(res)
                if res["x"] is None or res["status"] not in _SOLVED:
                    state["reason"] = f"(R, S) min-trace LMI: {res['status']}"
                    return None
                # the balancing coordinates of any solution are a better start for a retry
                state["G"] = res["G"]
                reasons = []
                for attempt in ("min-trace", "max-margin"):
                    if attempt == "max-margin":
                        # tr R̂ + tr Ŝ = 2 Σσ at the min-trace solution: allow twice that
                        res = _rs_step(b, gmid, res["G"], self.kappa, discrete,
                                       trace_bound=4.0 * float(np.sum(res["sigma"])), **kw)
                        stages.append(res)
                        if res["x"] is None or res["status"] not in _SOLVED:
                            reasons.append(f"max-margin LMI: {res['status']}")
                            break
                    try:
                        con = _rs_controller(b, res["G"], res["sigma"], gd, discrete,
                                             self.reduced_order_tol, **kw)
                    except SolverError as err:
                        reasons.append(f"{attempt}: controller LMI failed ({err.status})")
                        continue
                    stages.append(con)
                    if con["x"] is None or con["status"] not in _SOLVED:
                        reasons.append(f"{attempt}: controller LMI {con['status']}")
                        continue
                    out = accept(con["AK"], con["BK"], con["CK"], con["DK"], gam,
                                 {"order": con["order"], "sigma": res["sigma"],
                                  "cond_lyapunov": con["cond_lyapunov"],
                                  "gain_bound": con["tau"], "status": con["status"],
                                  "rs_solution": attempt})
                    if out is not None:
                        return out
                    reasons.append(f"{attempt}: {state['reason']}")
                state["reason"] = "; ".join(reasons)
                return None
            except (SolverError, np.linalg.LinAlgError, SystemError_) as err:
                state["reason"] = f"{type(err).__name__}: {err}"
                return None

        def step_logged(gam):
            state["reason"] = ""
            out = step(gam)
            return out, state["reason"]

        # near-singular problems (limit-form levels > 0) need shorter steps
        ratio = 0.2 if (st.R.levels or st.S.levels) else 0.1
        best, hlog = _homotopy(step_logged, gamma_opt, gamma_b, ratio=ratio,
                               confirm=verified, max_first_failures=climbs)
        # deliver the lowest level whose controller verifies (intermediate levels were
        # only checked for stability while the homotopy went on)
        best = next((out for out in reversed(successes) if verified(out)), None)
        if best is None and successes:
            # none of them verifies (e.g. solves cut short by a low max_iter): walk again,
            # verifying every level, so that failures move the walk further from γ_opt
            state.update(G=np.eye(n), rho=1e-6, eager=True)
            successes.clear()
            _, hlog2 = _homotopy(step_logged, gamma_opt, gamma_b, ratio=ratio,
                                 confirm=verified, max_first_failures=climbs)
            hlog += [{**entry, "eager": True} for entry in hlog2]
            best = next((out for out in reversed(successes) if verified(out)), None)
        for entry in hlog:  # the log says what the verification found
            match = [o for o in successes if o["gamma_target"] == entry["gamma"]]
            if not (entry["ok"] and match):
                continue
            o = match[-1]
            entry["gamma_verified"] = o["gamma_verified"]  # None: never needed
            why = failure(o) if o["verification"] is not None else None
            if why:
                entry["ok"] = False
                entry["reason"] = why
        if best is None:
            raise SolverError(
                "no controller could be reconstructed from the LMI solutions",
                status="reconstruction_failed", details={"gamma_opt": gamma_opt,
                                                         "homotopy": hlog,
                                                         "w_split": sw != 1.0},
                hint="a larger backoff, scale=True, or another solver")
        reached = best["gamma_target"]
        if reached > gamma_b * (1 + 1e-12):
            if self.gamma is not None:
                raise InfeasibleError(
                    f"could not construct a controller at gamma={gamma_b:.6g} "
                    f"(gamma_opt={gamma_opt:.6g}); the lowest level reached is {reached:.6g}",
                    status="reconstruction_failed", details={"homotopy": hlog},
                    hint="a larger gamma")
            warnings.warn(
                f"lmi_gimc: the controller for backoff {self.backoff:g} could not be built "
                f"reliably (the near-optimal controllers are too ill-conditioned); "
                f"delivered the one for backoff {reached / gamma_opt - 1:.3g} "
                f"(see info['backoff_achieved'])", stacklevel=3)
        K = best["K"]
        t_end = time.perf_counter()
        compile_time = sum(float(s.get("compile_time", 0.0)) for s in stages)
        solve_time = sum(float(s.get("solve_time", 0.0)) for s in stages)
        iterations = 0
        for s in stages:
            rep = s.get("report", {})
            iterations += int(rep.get("iterations", s.get("solver_iterations", 0)) or 0)
        info = {
            "solver": self.solver,
            "interface": self.interface,
            # status of the γ_opt pass selected (accepted "optimal_inaccurate" only with a
            # relative duality gap ≤ 1e-5, see _acceptable) and of the controller step
            "status": g["status"],
            "iterations": iterations,
            "compile_time": compile_time,
            "solve_time": solve_time,
            "synthesis_time": t_end - t_start,
            "n_sdp_solves": len(stages),
            "canonicalisation_cached": all(bool(s.get("cached")) for s in stages),
            "gamma_passes": g["passes"],
            "gamma_gap": g["gap"],
            "gamma_certified": g["certified"],
            "gamma_bounds": g.get("bounds"),
            "accuracy_method": ("distance to the farther certified bound" if g["certified"]
                                else "agreement of the passes, widened to the bounds there "
                                     "are and to the delivered controller's exact norm"),
            "structure": {"n": n, "R_limit_order": st.R.r, "S_limit_order": st.S.r,
                          "R_levels": st.R.levels, "S_levels": st.S.levels,
                          "R_infinite": st.R.infinite, "S_infinite": st.S.infinite},
            "route": {"df": "full information + exact disturbance estimate",
                      "oe": "dual of full information (output estimation)",
                      "rs": "elimination form (R, S) + closed-loop Lyapunov matrix"}[route],
            "backoff": self.backoff if self.gamma is None else None,
            "backoff_achieved": reached / gamma_opt - 1.0 if gamma_opt > 0 else math.inf,
            "gamma_b_requested": gamma_b,
            "homotopy": hlog,
            "controller_order": best["order"],
            "reduced_order": best["order"] < n,
            "controller_gain_bound": best["gain_bound"],
            "final_status": best["status"],
            "coupling_kappa": self.kappa if route == "rs" else None,
            # strictness margins actually used: the γ_opt LMIs are non-strict (0.0); the
            # controller-stage LMIs use eps·‖data‖₂ each (eps relative, see hinfsyn_lmi)
            "lmi_strictness": 0.0,
            # None, or the first failure and the Clarabel options of the retry
            "gamma_retry": retry,
            "lmi_strictness_controller": self.eps,
            "scaling": {"state": sc.t.tolist(), "u": sc.su.tolist(), "y": sc.sy.tolist()},
        }
        certificate: dict[str, Any] = {"scaled_state": sc.t}
        if route == "rs":
            info["cond_lyapunov"] = best["cond_lyapunov"]
            info["sigma"] = best["sigma"].tolist()
            certificate["sigma"] = best["sigma"]
        else:
            info["cond_R"] = best["cond_R"]
            certificate["R"] = best["R"]
        gamma_opt, accuracy = _bracketed(g, best["verification"]["gamma"])
        info["gamma_bound_delivered"] = best["verification"]["gamma"]
        design = Design.from_controller(
            "lmi", P, nmeas, ncon, K, gamma_opt=gamma_opt, gamma_opt_accuracy=accuracy,
            gamma_target=reached, info=info, certificate=certificate,
            verification=best["verification"])
        design.info["fastest_controller_pole"] = design.fastest_controller_pole
        return design


def _bracketed(g: dict[str, Any], delivered: float) -> tuple[float, float]:
    """γ_opt and its accuracy once a controller is verified: its exact norm bounds the
    infimum from above, so γ_opt is at most that and, where the γ stage certified no upper
    bound of its own, the accuracy reaches up to it."""
    gamma, acc = g["gamma"], g["accuracy"]
    lower, upper = g["bounds"]["lower"], g["bounds"]["upper"]
    if not math.isfinite(delivered):
        return gamma, acc
    upper = delivered if upper is None else min(upper, delivered)
    gamma = min(gamma, upper)
    if lower is not None:
        gamma = max(gamma, lower)
        acc = max(acc, gamma - lower)
    if not g["certified"]:
        acc = max(acc, upper - gamma)
    return gamma, acc


def _freeze(options: dict[str, Any] | None):
    return None if not options else tuple(sorted(options.items()))


@lru_cache(maxsize=16)
def _compiled(n, nw, nu, nz, ny, dt_kind, solver, frozen_opts, interface) -> LmiSynthesizer:
    return LmiSynthesizer(n, nw, nu, nz, ny, dt_kind, solver=solver,
                          solver_options=dict(frozen_opts or ()), interface=interface)


def compiled_lmi(n: int, nw: int, nu: int, nz: int, ny: int, dt_kind: str = "continuous",
                 solver: str = DEFAULT_SOLVER,
                 solver_options: dict[str, Any] | None = None,
                 interface: str = "direct") -> LmiSynthesizer:
    """The shared :class:`LmiSynthesizer` for this shape (created once, then reused)."""
    return _compiled(int(n), int(nw), int(nu), int(nz), int(ny), dt_kind, str(solver).upper(),
                     _freeze(solver_options), interface)


def hinfsyn_lmi(P, nmeas: int, ncon: int, *, backoff: float = 0.01,
                gamma: float | None = None, solver: str = DEFAULT_SOLVER,
                solver_options: dict[str, Any] | None = None, scale: bool = True,
                reduced_order_tol: float = 1e-6, eps: float | None = None,
                coupling_margin: float = 0.0, max_passes: int = 8, pass_rtol: float = 1e-6,
                use_cache: bool = True, interface: str = "direct",
                discrete_route: str = "bilinear") -> Design:
    """H∞ synthesis by bounded-real-lemma LMIs (elimination form); see the module docstring.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``, continuous or discrete.
    nmeas, ncon : int
        Number of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    backoff : float, default 0.01
        The controller is designed for ``γ_b = (1 + backoff)·γ_opt``: the optimum itself is
        reached only by controllers with poles at infinity. If ``γ_b`` cannot be reached
        numerically, the lowest verified level is delivered with a warning
        (``info["backoff_achieved"]``).
    gamma : float, optional
        Explicit target γ instead of the backoff; below ``γ_opt`` raises
        :class:`InfeasibleError`.
    solver : str, default "CLARABEL"
        Any installed cvxpy SDP solver (``"SCS"``, ``"MOSEK"`` where licensed, ...).
    solver_options : dict, optional
        Passed to the solver.
    scale : bool, default True
        Balance the plant before building the LMIs (undone in the controller).
    reduced_order_tol : float, default 1e-6
        Eigenvalues of ``S − R⁻¹`` below this fraction of the largest are dropped; the
        controller order is the number kept.
    eps : float, optional
        Strictness margin of the controller-stage LMIs relative to the norm of their data,
        default 1e-9 (above the solvers' feasibility tolerance; the controller is verified
        independently anyway). The γ_opt LMIs are solved non-strictly.
    coupling_margin : float, default 0.0
        ``κ − 1`` of the coupling ``[[R, κI], [κI, S]] ⪰ 0`` used for the controller
        (elimination route). ``κ > 1`` keeps ``S − R⁻¹`` away from singular but excludes
        reduced-order controllers and raises the reachable level.
    max_passes, pass_rtol
        Rescaling passes of the γ_opt computation and their relative stopping tolerance.
    use_cache : bool, default True
        Reuse compiled cvxpy problems of the same sizes.
    interface : {"direct", "cvxpy"}, default "direct"
        How Clarabel is called: ``"direct"`` hands it the conic data of the affine SDPs
        (``A x + s = b``, PSD triangle cones) without cvxpy, which saves cvxpy's per-solve
        parameter substitution and unpacking (~3 ms per SDP); ``"cvxpy"`` goes through
        the DPP-compiled cvxpy problems. Same problem, same γ_opt to its accuracy
        (tested). Every other solver always goes through cvxpy.
    discrete_route : {"bilinear", "direct"}, default "bilinear"
        Discrete plants: ``"bilinear"`` designs on the Tustin continuous equivalent
        (:mod:`lmi_gimc.bilinear`, ``α = 2/dt``; the same closed-loop norms) and maps the
        controller back, falling back to the discrete LMIs when a map or the design
        fails; ``"direct"`` uses the discrete LMIs (``A R Aᵀ − R``), which lose the slow
        dynamics of plants sampled fast (poles at ``z = 1 − 1e-10``: ``A ≈ I``).

    Returns
    -------
    Design
        ``gamma_opt`` (the LMI infimum) with ``gamma_opt_accuracy``; the controller
        ``K`` (``u = K y``) for ``γ_b``, verified by :meth:`Design.from_controller`
        (exact closed-loop norm ``gamma``, ``stable``). ``info`` holds solver, status,
        iterations, ``compile_time``/``solve_time``/``verify_time`` (s), the passes, and the
        conditioning figures (``cond_R``, ``cond_S``, ``cond_lyapunov``,
        ``controller_norm_bound``, ``fastest_controller_pole``, ``controller_order``),
        ``lmi_strictness`` (margin of the γ_opt LMIs: 0.0, non-strict),
        ``lmi_strictness_controller`` (``eps``) and ``gamma_retry`` (None, or the first
        failure and the options of the retry).

    Raises
    ------
    AssumptionError
        ``(A, B2)`` not stabilisable or ``(C2, A)`` not detectable.
    InfeasibleError
        An explicit ``gamma`` below the optimum.
    SolverError
        The solver did not reach an optimal solution (status, residuals and a hint), or
        ``solver`` is not an installed SDP solver.
    """
    syn = LmiSynthesizer.for_plant(
        P, nmeas, ncon, solver=solver, solver_options=solver_options, backoff=backoff,
        gamma=gamma, scale=scale, reduced_order_tol=reduced_order_tol, eps=eps,
        coupling_margin=coupling_margin, max_passes=max_passes, pass_rtol=pass_rtol,
        use_cache=use_cache, interface=interface, discrete_route=discrete_route)
    return syn.solve(P, nmeas, ncon)

