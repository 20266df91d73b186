"""Affine conic programs -> Clarabel (directly) or any cvxpy solver: the conic layer.

Every convex method of the library (the LMI method, the Youla SOCP, and any later one)
states its problem here in one of two forms and gets back solver-independent results:

* **Affine SDP** ``minimise qᵀx`` subject to ``G_i(x) = G_i0 + Σ_k x_k G_ik ⪰ 0`` for
  blocks of sizes ``m_i`` (``m_i < 0``: a second-order cone of dimension ``−m_i`` on the
  vector ``G_i(x) = (t, v)``, ``‖v‖ ≤ t``). :func:`get_sdp` returns a compiled problem for
  the sizes (from an LRU cache): :class:`ClarabelSDP` (``solver=DIRECT_CLARABEL``: the
  conic form ``A x + s = b`` goes to Clarabel as it is) or :class:`AffineSDP` (a
  DPP-compiled cvxpy problem, any installed SDP solver, see :func:`sdp_solvers`).
  ``sdp.solve(data, solver, options, q)`` with ``data = [(G0 (m, m), Gk (nvar, m, m)),
  ...]`` returns a dict: ``status`` (cvxpy's vocabulary), ``x`` (None unless solved),
  ``duals`` (one symmetric matrix per PSD block, a vector per cone), ``compile_time`` and
  ``solve_time`` (s), ``report`` (iterations, objectives, residuals, raw solver status).
* **Clarabel standard form** ``minimise ½xᵀPx + qᵀx`` s.t. ``A x + s = b``, ``s ∈ K``
  (:class:`ConicData`), solved by :func:`run_clarabel` over a list of option sets (the
  first, then retries) until one ends in a stopping status; a method builds the rows
  with :func:`svec_index` (Clarabel's PSD triangle order) and ``clarabel`` cone objects.

Both paths share the option handling (:func:`clarabel_settings`), the status mapping
(:func:`clarabel_status`, Clarabel's statuses in cvxpy's names; :data:`SOLVED`,
:data:`INFEASIBLE`), the errors (:func:`status_error`: a status that is not a solution
becomes :class:`~lmi_gimc.errors.InfeasibleError` or
:class:`~lmi_gimc.errors.SolverError` with the solver's report) and :func:`retry`, which
re-solves with extra options (e.g.
:func:`clarabel_retries`) until a result is accepted. Solver installation problems
are :class:`~lmi_gimc.errors.SolverError` naming what is installed
(:func:`check_solver`). A method that models its program in cvxpy itself (the
multiobjective synthesis) solves it through :func:`solve_cvxpy`: the same statuses and
errors, and retries with Clarabel's chordal decomposition toggled and a larger static
regularisation.

The cache of compiled SDPs is module-level; :func:`clear_cache` empties it and
:func:`cached_sdps` lists it. docs/architecture.md describes the layer.

Examples
--------
``minimise x`` subject to ``[[x, 1], [1, 1]] ⪰ 0`` (optimum ``x = 1``):

>>> import numpy as np
>>> from lmi_gimc.synthesis import conic
>>> G0 = np.array([[0.0, 1.0], [1.0, 1.0]])
>>> Gk = np.zeros((1, 2, 2)); Gk[0, 0, 0] = 1.0
>>> sdp, _ = conic.get_sdp((2,), 1, use_cache=False, solver=conic.DIRECT_CLARABEL)
>>> res = sdp.solve([(G0, Gk)], conic.DIRECT_CLARABEL, {})
>>> res["status"], round(float(res["x"][0]), 6)
('optimal', 1.0)
"""

from __future__ import annotations

import math
import threading
import time
import warnings
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from ..errors import InfeasibleError, OptionError, SolverError

__all__ = [
    "DEFAULT_SOLVER",
    "DIRECT_CLARABEL",
    "SOLVED",
    "INFEASIBLE",
    "sdp_solvers",
    "check_solver",
    "AffineSDP",
    "ClarabelSDP",
    "ConicData",
    "ClarabelRun",
    "get_sdp",
    "cached_sdps",
    "clear_cache",
    "svec_index",
    "clarabel_settings",
    "clarabel_status",
    "run_clarabel",
    "retry",
    "clarabel_retries",
    "status_error",
    "solve_cvxpy",
    "unit_objective",
]

DEFAULT_SOLVER = "CLARABEL"

#: statuses with a usable primal solution
SOLVED = ("optimal", "optimal_inaccurate")
#: statuses that certify (or nearly) primal infeasibility
INFEASIBLE = ("infeasible", "infeasible_inaccurate")

#: name of the direct Clarabel interface in the ``solver`` slot of :func:`get_sdp`
DIRECT_CLARABEL = "CLARABEL (direct)"
#: the solver slot of the structured interior-point method (:mod:`.ipm`)
STRUCTURED_IPM = "IPM (structured)"

_INSTALL_HINTS = {
    "CLARABEL": "pip install clarabel",
    "SCS": "pip install scs",
    "MOSEK": "pip install mosek (needs a licence, see mosek.com)",
    "CVXOPT": "pip install cvxopt",
    "SDPA": "pip install sdpa-python",
    "COPT": "pip install coptpy (needs a licence)",
}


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


def check_solver(solver: str) -> str:
    """``solver`` upper-cased if it is an installed cvxpy SDP solver, else SolverError."""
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


def _entries(m: int) -> int:
    """Entries of the data of one cone: ``m > 0`` an m × m PSD block, ``m < 0`` a
    second-order cone of dimension ``−m``."""
    return m * m if m > 0 else -m


class AffineSDP:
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
        self.q.value = unit_objective(self.nvar)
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
        self.q.value = unit_objective(self.nvar) if q is None else np.asarray(q, dtype=float)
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


_CLARABEL_STATUS = {
    "Solved": "optimal", "AlmostSolved": "optimal_inaccurate",
    "PrimalInfeasible": "infeasible", "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "DualInfeasible": "unbounded", "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "user_limit", "MaxTime": "user_limit",
    "NumericalError": "solver_error", "InsufficientProgress": "solver_error",
}


@lru_cache(maxsize=64)
def svec_index(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def faer_settings() -> dict[str, Any]:
    """``{"direct_solve_method": "faer", "max_threads": 1}`` when the installed Clarabel
    solves with the faer factorisation, else ``{}`` (its default, qdldl); a new dict on
    every call. One thread: a second one costs more than it gains on two cores
    (benchmarks/RESULTS.md, "Clarabel settings")."""
    return dict(_faer_settings())


@lru_cache(maxsize=1)
def _faer_settings() -> dict[str, Any]:
    import clarabel
    import scipy.sparse as sp

    opts = {"direct_solve_method": "faer", "max_threads": 1}
    try:
        settings = clarabel_settings(opts)
        sol = clarabel.DefaultSolver(sp.csc_matrix((1, 1)), np.array([1.0]),
                                     sp.csc_matrix(np.array([[-1.0]])), np.array([0.0]),
                                     [clarabel.NonnegativeConeT(1)], settings).solve()
    except Exception:  # noqa: BLE001 - any failure means: not available
        return {}
    return opts if str(sol.status) == "Solved" else {}


def clarabel_status(sol, options: dict[str, Any], has_x: bool) -> str:
    """cvxpy's name for a Clarabel status; with ``accept_unknown`` (as in cvxpy) an
    "InsufficientProgress" stop that returned an iterate counts as "optimal_inaccurate"."""
    raw = str(sol.status)
    if raw == "InsufficientProgress" and options.get("accept_unknown") and has_x:
        return "optimal_inaccurate"
    return _CLARABEL_STATUS.get(raw, "solver_error")


class ClarabelSDP:
    """The same affine SDP as :class:`AffineSDP`, handed to Clarabel directly.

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
        """Solve with ``data = [(G0 (m, m), Gk (nvar, m, m)), ...]`` (a vector ``G0`` and
        ``Gk (nvar, k)`` for a cone) and objective ``qᵀx`` (default ``x[-1]``)."""
        import scipy.sparse as sp

        t0 = time.perf_counter()
        clarabel_settings(options)  # a bad option is reported before any work
        A, b, cones = self._rows(data, options.get("input_sparse_dropzeros", True))
        if self._objective is None:  # no quadratic term
            self._objective = sp.csc_matrix((self.nvar, self.nvar))
        q = unit_objective(self.nvar) if q is None else np.asarray(q, dtype=float)
        t1 = time.perf_counter()
        run = run_clarabel(ConicData(self._objective, q, A, b, cones), [options],
                           errors="raise")
        ok = run.x is not None
        return {
            "status": run.status,
            "x": run.x,
            "duals": _unpack_duals(run.solution.z, self.sizes) if ok else None,
            "compile_time": t1 - t0,
            "solve_time": run.solve_time,
            "report": run.report,
        }

    def _rows(self, data, dropzeros: bool):
        """``(A, b, cones)`` of the blocks; ``dropzeros`` False stores every entry of A."""
        import clarabel
        import scipy.sparse as sp

        cols_b, cols_A, cones = [], [], []
        for (G0, Gk), m in zip(data, self.sizes, strict=True):
            G0 = np.asarray(G0, dtype=float)
            Gk = np.asarray(Gk, dtype=float)
            if m < 0:  # second-order cone: G0 + Σ x_k G_k = (t, v), ‖v‖ ≤ t
                cols_b.append(G0)
                cols_A.append(-Gk.T)
                cones.append(clarabel.SecondOrderConeT(-m))
                continue
            ij, ji, w = svec_index(m)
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
        if dropzeros:
            mask = At != 0
            var, row = np.nonzero(mask)  # column by column: CSC order
            indptr = np.zeros(ncol + 1, dtype=np.int32)  # int32: scipy skips a downcast
            np.cumsum(mask.sum(axis=1), out=indptr[1:])
            A = sp.csc_matrix((At[var, row], row.astype(np.int32), indptr), shape=Ad.shape)
        else:  # every entry stored, zeros included
            A = sp.csc_matrix((At.ravel(), np.tile(np.arange(rows), ncol),
                               np.arange(0, rows * ncol + 1, rows)), shape=Ad.shape)
        return A, b, cones


# ----------------------------------------------------------------------------------------
# Clarabel's standard form and the one runner
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ConicData:
    """``minimise ½xᵀPx + qᵀx`` s.t. ``A x + s = b``, ``s ∈ cones`` (Clarabel's form).

    ``P``, ``A`` scipy CSC matrices (``P`` upper triangular), ``cones`` a list of
    ``clarabel`` cone objects whose dimensions add up to ``A``'s rows.
    """

    P: Any
    q: np.ndarray
    A: Any
    b: np.ndarray
    cones: list


@dataclass
class ClarabelRun:
    """What :func:`run_clarabel` found.

    ``status`` in cvxpy's names (:func:`clarabel_status`); ``x`` the primal solution when
    the status is in :data:`SOLVED` (else None); ``solution`` Clarabel's result object of
    the last attempt (None if it raised); ``solve_time`` (s) summed over the attempts;
    ``attempt`` the index of the last attempt made (0: no retry); ``error`` the last
    exception Clarabel raised, None once an attempt stopped the run.
    """

    status: str
    x: np.ndarray | None
    solution: Any
    solve_time: float
    attempt: int
    error: Exception | None

    @property
    def report(self) -> dict[str, Any]:
        """Iterations, objectives, residuals and the raw status of the last attempt."""
        sol = self.solution
        if sol is None:
            return {}
        return {"iterations": sol.iterations, "primal_objective": sol.obj_val,
                "dual_objective": sol.obj_val_dual, "primal_residual": sol.r_prim,
                "dual_residual": sol.r_dual, "solver_status": str(sol.status)}


def run_clarabel(data: ConicData, attempts: Sequence[dict[str, Any]], *,
                 stop: Sequence[str] = SOLVED + INFEASIBLE,
                 errors: str = "retry") -> ClarabelRun:
    """Solve ``data`` with Clarabel under each option set of ``attempts`` in turn, until
    an attempt ends in a status of ``stop`` (one that is in :data:`SOLVED` only with a
    primal solution).

    ``errors="retry"``: an exception from Clarabel moves on to the next attempt;
    ``"raise"``: it is raised as :class:`SolverError`. A bad option raises
    :class:`SolverError` (:func:`clarabel_settings`) either way.
    """
    import clarabel

    status, x, sol, error, solve_time, attempt = "solver_error", None, None, None, 0.0, 0
    for k, opts in enumerate(attempts):
        attempt = k
        settings = clarabel_settings(opts)
        ts = time.perf_counter()
        try:
            sol = clarabel.DefaultSolver(data.P, data.q, data.A, data.b, data.cones,
                                         settings).solve()
        except Exception as err:  # noqa: BLE001 - Clarabel raises plain exceptions
            solve_time += time.perf_counter() - ts
            if errors == "raise":
                raise SolverError(f"Clarabel failed: {err}", status="solver_error",
                                  hint="solver='SCS' or 'MOSEK', looser solver_options, or "
                                       "check the plant scaling") from err
            error, sol, x = err, None, None
            continue
        solve_time += time.perf_counter() - ts
        has_x = sol.x is not None and len(sol.x) == len(data.q)
        status = clarabel_status(sol, opts, has_x)
        x = np.array(sol.x, dtype=float) if status in SOLVED and has_x else None
        if status in stop and (status not in SOLVED or has_x):
            error = None
            break
    return ClarabelRun(status, x, sol, solve_time, attempt, error)


def clarabel_retries(options: dict[str, Any], *more: dict[str, Any]) -> tuple[dict, ...]:
    """Extra Clarabel settings for re-solving a failed SDP: its equilibration toggled,
    then a larger static regularisation (1e-6), then ``more`` (for :func:`retry`)."""
    return ({"equilibrate_enable": not options.get("equilibrate_enable", True)},
            {"static_regularization_constant": 1e-6}, *more)


def retry(solve: Callable[[dict[str, Any]], dict[str, Any]], options: dict[str, Any],
          retries: Sequence[dict[str, Any]],
          ok: Callable[[dict[str, Any]], bool]) -> tuple[dict[str, Any] | None,
                                                          dict[str, Any] | None]:
    """Re-solve with ``{**options, **extra}`` for each ``extra`` of ``retries`` in turn:
    the first result that ``ok`` accepts and its ``extra``, or ``(None, None)``."""
    for extra in retries:
        again = solve({**options, **extra})
        if ok(again):
            return again, extra
    return None, None


def _cvxpy_attempts(solver: str, options: dict[str, Any]) -> list[dict[str, Any]]:
    """The options of the first solve and of its retries after a solver failure.

    Clarabel's chordal decomposition splits an LMI with zero blocks into smaller cones; on
    some of these programs it is what fails, on others what succeeds, so a failed solve is
    repeated with it toggled, then with a 100× and a 10⁴× larger static regularisation
    of the KKT system (which rescues factorisations of badly scaled data; the solution's
    own LMI residual is checked afterwards).
    """
    if solver != "CLARABEL":
        return [options]
    chordal = bool(options.get("chordal_decomposition_enable", True))
    return [options, {**options, "chordal_decomposition_enable": not chordal},
            {**options, "static_regularization_constant": 1e-6},
            {**options, "static_regularization_constant": 1e-4}]


def solve_cvxpy(problem, solver: str, options: dict[str, Any], what: str) -> dict[str, Any]:
    """Solve a cvxpy problem built by a method (with the retries of :func:`_cvxpy_attempts`);
    the solver's figures: ``status``, ``solver``, ``attempt``, ``total_time``,
    ``solve_time``, ``iterations``.

    Raises InfeasibleError (infeasible at the last attempt), OptionError (options the
    solver rejects) or SolverError.
    """
    import cvxpy as cp

    t0 = time.perf_counter()
    failures = []
    for k, opts in enumerate(_cvxpy_attempts(solver, options)):
        try:
            problem.solve(solver=solver, **opts)
        except cp.error.SolverError as err:
            failures.append(str(err))
            continue
        except (TypeError, ValueError) as err:
            raise OptionError(f"solver_options: {solver} rejects them: {err}") from err
        if problem.status in SOLVED:
            st = problem.solver_stats
            return {"status": problem.status, "solver": solver, "attempt": k,
                    "total_time": time.perf_counter() - t0, "solve_time": st.solve_time,
                    "iterations": st.num_iters}
        failures.append(problem.status)
    details = {"failures": failures, "total_time": time.perf_counter() - t0}
    if failures[-1] in INFEASIBLE:
        raise InfeasibleError(f"{what}: the LMIs are infeasible", status=failures[-1],
                              details=details)
    raise SolverError(f"{what}: {solver} did not return a solution ({failures[-1]})",
                      status="solver_error", details=details,
                      hint="solver_options (e.g. max_iter), a larger backoff, or solver='SCS'")


def unit_objective(nvar: int) -> np.ndarray:
    """The objective vector ``e_last`` (minimise the last variable)."""
    q = np.zeros(nvar)
    q[-1] = 1.0
    return q


def _cvxpy_duals(constraints, sizes: tuple[int, ...]) -> list[np.ndarray] | None:
    """Dual values of the constraints of :class:`AffineSDP` (PSD: symmetric matrices)."""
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
        ij, ji, w = svec_index(m)
        Z = np.zeros(m * m)
        Z[ij] = z[k:k + t] / (2 * w)
        Z[ji] = z[k:k + t] / (2 * w)
        out.append(Z.reshape(m, m))
        k += t
    return out if k == z.size else None


#: compiled SDPs by (thread, sizes, nvar, direct): a compiled problem holds the data of
#: the solve in progress, so each thread has its own; the lock guards the dictionary
_CACHE: OrderedDict[tuple, AffineSDP | ClarabelSDP] = OrderedDict()
_CACHE_SIZE = 32
_CACHE_LOCK = threading.Lock()


def get_sdp(sizes: tuple[int, ...], nvar: int, use_cache: bool = True,
             solver: str = DEFAULT_SOLVER) -> tuple[AffineSDP | ClarabelSDP, bool]:
    """A compiled SDP for these sizes (from this thread's entries of the LRU cache when
    possible; thread-safe): a :class:`ClarabelSDP` for ``solver=DIRECT_CLARABEL``, else an
    :class:`AffineSDP`.

    Returns ``(sdp, cached)``.
    """
    direct = solver == DIRECT_CLARABEL
    shape = (tuple(int(m) for m in sizes), int(nvar))
    key = (threading.get_ident(), *shape, direct)
    with _CACHE_LOCK:
        if use_cache and key in _CACHE:
            _CACHE.move_to_end(key)
            return _CACHE[key], True
    sdp = (ClarabelSDP if direct else AffineSDP)(*shape)
    if use_cache:
        with _CACHE_LOCK:
            _CACHE[key] = sdp
            while len(_CACHE) > _CACHE_SIZE:
                _CACHE.popitem(last=False)
    return sdp, False


def cached_sdps() -> list[AffineSDP | ClarabelSDP]:
    """The compiled SDPs in the cache, least recently used first (for inspection)."""
    with _CACHE_LOCK:
        return list(_CACHE.values())


def clear_cache() -> None:
    """Forget every compiled SDP."""
    with _CACHE_LOCK:
        _CACHE.clear()


def _sym(M: np.ndarray) -> np.ndarray:
    return (M + M.T) / 2


def status_error(res: dict, what: str, solver: str) -> SolverError:
    """The error for a result ``res`` (``status``, ``report``) that is not a solution:
    :class:`InfeasibleError` for an infeasible status, else :class:`SolverError` with the
    solver's report and what to try."""
    status = res["status"]
    details = dict(res.get("report", {}))
    if status in INFEASIBLE:
        return InfeasibleError(
            f"{what}: the LMIs are infeasible", status=status, details=details,
            hint="a larger gamma target; check that the plant is stabilisable/detectable")
    return SolverError(
        f"{what}: {solver} did not return an optimal solution (solver report: {details})",
        status=status, details=details,
        hint="solver='CLARABEL' (default) or 'MOSEK'; solver_options (e.g. "
             "{'max_iter': 1000}); scale=True; or regularise the plant (a small W2)")
