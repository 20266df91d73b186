"""Stage 5 of the LMI method: :class:`LmiSynthesizer` runs the stages
(:mod:`.structure`, :mod:`.gamma`, :mod:`.reconstruct`, :mod:`.homotopy`) on one plant and
wraps the verified controller as a :class:`~lmi_gimc.synthesis.Design`;
:func:`hinfsyn_lmi` is the method's entry point."""

from __future__ import annotations

import math
import time
from functools import lru_cache
from typing import Any

import numpy as np

from ...assumptions import check_assumptions
from ...bilinear import bilinear_to_continuous, bilinear_to_discrete, tustin_alpha
from ...errors import (
    AssumptionError,
    InfeasibleError,
    LmiGimcError,
    OptionError,
    SolverError,
    SystemError_,
)
from ...systems import PlantBlocks, as_statespace, is_continuous, partition
from ..conic import DEFAULT_SOLVER, DIRECT_CLARABEL, STRUCTURED_IPM, check_solver
from ..conic import clear_cache as clear_sdp_cache
from ..result import Design
from .gamma import GammaStage, gamma_stage, target_level
from .homotopy import delivered_level, reach_target
from .reconstruct import ControllerProblem, Level, controller_problem
from .structure import DesignPlant, design_plant

__all__ = ["LmiSynthesizer", "compiled_lmi", "hinfsyn_lmi", "clear_cache"]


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

#: states from which ``interface="auto"`` solves the LMIs by the structured interior point
#: (below, Clarabel directly is faster; docs/lmi.md, "Structured interior point")
IPM_MIN_STATES = 10

#: ``info["route"]`` of each controller route
_ROUTES = {"df": "full information + exact disturbance estimate",
           "oe": "dual of full information (output estimation)",
           "rs": "elimination form (R, S) + closed-loop Lyapunov matrix"}


def clear_cache() -> None:
    """Forget every compiled LMI problem (and the shared synthesizers)."""
    clear_sdp_cache()
    _compiled.cache_clear()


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
    backoff, gamma, scale, reduced_order_tol, eps, coupling_margin, max_passes, pass_rtol,
    gamma_runs
        See :func:`hinfsyn_lmi`.

    Notes
    -----
    The compiled problems live in the LRU cache of :mod:`lmi_gimc.synthesis.conic`, keyed by
    the LMI sizes, which depend on the dimensions and on the ranks of ``[B2ᵀ D12ᵀ]`` and
    ``[C2 D21]``; plants of the same structure re-solve without canonicalisation
    (``info["compile_time"]`` then only holds the parameter substitution).
    """

    def __init__(self, n: int, nw: int, nu: int, nz: int, ny: int,
                 dt_kind: str = "continuous", *, solver: str = DEFAULT_SOLVER,
                 solver_options: dict[str, Any] | None = None, backoff: float = 0.01,
                 gamma: float | None = None, scale: bool = True,
                 reduced_order_tol: float = 1e-6, eps: float | None = None,
                 coupling_margin: float = 0.0, max_passes: int = 8,
                 pass_rtol: float = 1e-6, use_cache: bool = True, interface: str = "auto",
                 discrete_route: str = "bilinear", gamma_runs: int = 2):
        if dt_kind not in ("continuous", "discrete"):
            raise SystemError_(f"dt_kind must be 'continuous' or 'discrete', got {dt_kind!r}")
        self.dims = (int(n), int(nw), int(nu), int(nz), int(ny))
        self.dt_kind = dt_kind
        self.solver = check_solver(solver)
        opts = dict(_DEFAULT_OPTIONS.get(self.solver, {}))
        opts.update(solver_options or {})
        self.solver_options = opts
        self._user_options = dict(solver_options or {})
        if interface not in ("auto", "direct", "cvxpy", "ipm"):
            raise LmiGimcError("interface must be 'auto', 'direct', 'cvxpy' or 'ipm', got "
                               f"{interface!r}")
        if interface == "auto":
            interface = "ipm" if int(n) >= IPM_MIN_STATES else "direct"
        #: "direct": the conic data go to Clarabel without cvxpy; "ipm": the structured
        #: interior point (Clarabel where it does not finish)
        self.interface = interface if self.solver == "CLARABEL" else "cvxpy"
        self._solver_key = {"direct": DIRECT_CLARABEL, "ipm": STRUCTURED_IPM}.get(
            self.interface, self.solver)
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
        if (isinstance(gamma_runs, bool | np.bool_)
                or not isinstance(gamma_runs, int | np.integer) or gamma_runs not in (1, 2)):
            raise OptionError(f"gamma_runs must be 1 or 2, got {gamma_runs!r}")
        self.gamma_runs = int(gamma_runs)
        #: the options again, for the continuous synthesizer of the bilinear route
        self._kwargs = dict(solver=solver, solver_options=solver_options, backoff=backoff,
                            gamma=gamma, scale=scale, reduced_order_tol=reduced_order_tol,
                            eps=eps, coupling_margin=coupling_margin,
                            max_passes=max_passes, pass_rtol=pass_rtol,
                            use_cache=use_cache, interface=interface,
                            gamma_runs=gamma_runs)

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
        except InfeasibleError:
            raise
        except SolverError as err:
            if err.status == "reconstruction_failed" and err.details.get("w_split"):
                return self._solve_direct(P, b0, nmeas, ncon, discrete, w_split=False)
            if err.status == "reconstruction_failed" or not self.scale:
                raise
            # the γ_opt passes failed on the balanced plant: the whole design unbalanced
            design = self._solve_direct(P, b0, nmeas, ncon, discrete, scale=False)
            design.info["gamma_stage_plant"] = (f"plant as given (on the balanced plant: "
                                                f"{str(err).splitlines()[0][:160]})")
            return design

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
            info=info, certificate=dc.certificate.method_data())
        if not design.verified:
            return None
        design.info["fastest_controller_pole"] = design.fastest_controller_pole
        return design

    def _solve_direct(self, P, b0: PlantBlocks, nmeas: int, ncon: int, discrete: bool,
                      w_split: bool = True, scale: bool | None = None) -> Design:
        """The LMI design on ``P`` itself (continuous or discrete LMIs), stage by stage;
        ``w_split``: the controller stage of the elimination route scales z and w by
        1/√γ_opt each (else z by 1/γ_opt); ``scale``: balance the plant (default: the
        synthesizer's setting)."""
        t_start = time.perf_counter()
        scale = self.scale if scale is None else scale
        dp = design_plant(b0, scale, discrete)
        gs = gamma_stage(dp.b, dp.structure, discrete, solver=self.solver,
                         solver_key=self._solver_key, options=self.solver_options,
                         use_cache=self.use_cache, max_passes=self.max_passes,
                         pass_rtol=self.pass_rtol, n_runs=self.gamma_runs)
        g = gs.result
        stages: list[dict[str, Any]] = [dict(p) for p in g["passes"]]
        where = "scaled plant" if scale else "plant as given"
        try:
            cp, best, hlog, reached = self._controller_stage(P, nmeas, ncon, dp, gs, stages,
                                                             w_split, discrete)
        except SolverError as err:
            if err.status != "reconstruction_failed" or not scale:
                raise
            # the controller stage on the unscaled plant, γ_opt still from the scaled one
            dp = design_plant(b0, False, discrete)
            cp, best, hlog, reached = self._controller_stage(P, nmeas, ncon, dp, gs, stages,
                                                             w_split, discrete)
            where = "plant as given (the scaled plant's reconstruction failed)"
        info = self._info(gs, dp, cp, best, hlog, stages, time.perf_counter() - t_start)
        info["controller_stage_plant"] = where
        certificate: dict[str, Any] = {"scaled_state": dp.scaling.t}
        if cp.route == "rs":
            certificate["sigma"] = best.sigma
        else:
            certificate["R"] = best.R
        gamma_opt, accuracy = _bracketed(g, best.verification["gamma"])
        info["gamma_bound_delivered"] = best.verification["gamma"]
        design = Design.from_controller(
            "lmi", P, nmeas, ncon, best.K, gamma_opt=gamma_opt, gamma_opt_accuracy=accuracy,
            gamma_target=reached, info=info, certificate=certificate,
            verification=best.verification)
        design.info["fastest_controller_pole"] = design.fastest_controller_pole
        return design

    def _controller_stage(self, P, nmeas: int, ncon: int, dp: DesignPlant, gs: GammaStage,
                          stages: list[dict[str, Any]], w_split: bool, discrete: bool):
        """The controller stage on ``dp``: ``(problem, best level, homotopy log, level
        delivered)``; raises SolverError ``reconstruction_failed`` when no level verifies."""
        g = gs.result
        gamma_b = target_level(g, self.gamma, self.backoff)
        kw = dict(eps=self.eps, solver=self._solver_key, options=gs.options,
                  use_cache=self.use_cache)
        cp = controller_problem(
            P, nmeas, ncon, dp, g, gamma_b, w_split=w_split, discrete=discrete,
            kappa=self.kappa, reduced_order_tol=self.reduced_order_tol, kw=kw,
            keep_pattern=(self.solver == "CLARABEL"
                          and "input_sparse_dropzeros" not in self._user_options))
        best, hlog = reach_target(cp, stages)
        reached = delivered_level(cp, best, hlog, explicit_gamma=self.gamma is not None,
                                  backoff=self.backoff)
        return cp, best, hlog, reached

    def _info(self, gs: GammaStage, dp: DesignPlant, cp: ControllerProblem, best: Level,
              hlog: list[dict[str, Any]], stages: list[dict[str, Any]],
              synthesis_time: float) -> dict[str, Any]:
        """``Design.info`` of an LMI design (the keys are listed in docs/lmi.md)."""
        g, st, sc, n = gs.result, dp.structure, dp.scaling, cp.n
        iterations = 0
        for s in stages:
            rep = s.get("report", {})
            iterations += int(rep.get("iterations", s.get("solver_iterations", 0)) or 0)
        info = {
            "solver": self.solver,
            "interface": self.interface,
            # status of the γ_opt pass selected and of the controller step
            "status": g["status"],
            "iterations": iterations,
            "compile_time": sum(float(s.get("compile_time", 0.0)) for s in stages),
            "solve_time": sum(float(s.get("solve_time", 0.0)) for s in stages),
            "synthesis_time": synthesis_time,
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
            "route": _ROUTES[cp.route],
            "backoff": self.backoff if self.gamma is None else None,
            "backoff_achieved": (best.gamma_target / cp.gamma_opt - 1.0 if cp.gamma_opt > 0
                                 else math.inf),
            "gamma_b_requested": cp.gamma_b,
            "homotopy": hlog,
            "controller_order": best.order,
            "reduced_order": best.order < n,
            "controller_gain_bound": best.gain_bound,
            "final_status": best.status,
            "coupling_kappa": self.kappa if cp.route == "rs" else None,
            # strictness margins: the γ_opt LMIs are non-strict, the controller-stage
            # LMIs use eps·‖data‖₂ each
            "lmi_strictness": 0.0,
            "gamma_retry": gs.retry,
            "lmi_strictness_controller": self.eps,
            "scaling": {"state": sc.t.tolist(), "u": sc.su.tolist(), "y": sc.sy.tolist()},
        }
        if cp.route == "rs":
            info["cond_lyapunov"] = best.cond_lyapunov
            info["sigma"] = best.sigma.tolist()
        else:
            info["cond_R"] = best.cond_R
        return info


def _bracketed(g: dict[str, Any], delivered: float) -> tuple[float, float]:
    """γ_opt and its accuracy once a controller is verified: its exact norm bounds the
    infimum from above, so γ_opt is at most that; where the γ stage certified no upper
    bound of its own, the accuracy reaches up to it, and where it did, the bracket is
    narrowed to it (the accuracy at least 1e-6·γ_opt then)."""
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
    elif lower is not None:
        acc = min(acc, max(upper - gamma, gamma - lower, 1e-6 * abs(gamma)))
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
                 interface: str = "auto") -> LmiSynthesizer:
    """The shared :class:`LmiSynthesizer` for this shape (created once, then reused)."""
    return _compiled(int(n), int(nw), int(nu), int(nz), int(ny), dt_kind, str(solver).upper(),
                     _freeze(solver_options), interface)


def hinfsyn_lmi(P, nmeas: int, ncon: int, *, backoff: float = 0.01,
                gamma: float | None = None, solver: str = DEFAULT_SOLVER,
                solver_options: dict[str, Any] | None = None, scale: bool = True,
                reduced_order_tol: float = 1e-6, eps: float | None = None,
                coupling_margin: float = 0.0, max_passes: int = 8, pass_rtol: float = 1e-6,
                use_cache: bool = True, interface: str = "auto",
                discrete_route: str = "bilinear", gamma_runs: int = 2) -> Design:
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
    solver, solver_options : str, default "CLARABEL"; dict, optional
        Any installed cvxpy SDP solver (``"SCS"``, ``"MOSEK"`` where licensed, ...), and
        its options (with ``interface="ipm"``, Clarabel's, for the solves it takes).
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
        ``κ − 1`` of the coupling ``[[R, κI], [κI, S]] ⪰ 0`` of the controller stage:
        ``κ > 1`` keeps ``S − R⁻¹`` regular, excludes reduced orders, raises the level.
    max_passes, pass_rtol
        Rescaling passes of the γ_opt computation and their relative stopping tolerance.
    use_cache : bool, default True
        Reuse compiled cvxpy problems of the same sizes.
    interface : {"auto", "direct", "cvxpy", "ipm"}, default "auto"
        Clarabel gets the conic data directly or through DPP-compiled cvxpy problems;
        ``"ipm"``: the structured interior point (:mod:`lmi_gimc.synthesis.ipm`, Clarabel
        where it does not finish); ``"auto"``: ``"ipm"`` from :data:`IPM_MIN_STATES`
        states on, else ``"direct"`` (docs/lmi.md). Other solvers go through cvxpy.
    discrete_route : {"bilinear", "direct"}, default "bilinear"
        Discrete plants: ``"bilinear"`` designs on the Tustin equivalent (the same norms)
        and maps the controller back, with the discrete LMIs as fallback; ``"direct"``:
        the discrete LMIs, which lose the slow modes of plants sampled fast (docs/lmi.md).
    gamma_runs : {1, 2}, default 2
        ``1`` skips the γ stage's second run: faster; the accuracy may be wider (docs/lmi.md).

    Returns
    -------
    Design
        ``gamma_opt`` (the LMI infimum) with ``gamma_opt_accuracy``; the controller
        ``K`` (``u = K y``) for ``γ_b``, verified by :meth:`Design.from_controller`
        (exact closed-loop norm ``gamma``, ``stable``). ``info``: solver, status, timings
        (s), the passes and bounds, the homotopy, conditioning (``cond_R`` or
        ``cond_lyapunov``, ``controller_gain_bound``, ``fastest_controller_pole``,
        ``controller_order``), ``gamma_retry``.

    Raises
    ------
    AssumptionError
        ``(A, B2)`` not stabilisable or ``(C2, A)`` not detectable.
    InfeasibleError
        An explicit ``gamma`` below the optimum.
    SolverError
        No optimal solution (status, residuals, a hint), or ``solver`` not installed.
    """
    syn = LmiSynthesizer.for_plant(
        P, nmeas, ncon, solver=solver, solver_options=solver_options, backoff=backoff,
        gamma=gamma, scale=scale, reduced_order_tol=reduced_order_tol, eps=eps,
        coupling_margin=coupling_margin, max_passes=max_passes, pass_rtol=pass_rtol,
        use_cache=use_cache, interface=interface, discrete_route=discrete_route,
        gamma_runs=gamma_runs)
    return syn.solve(P, nmeas, ncon)
