"""The two semidefinite programs of the SGC route, built and solved with cvxpy.

Stage 1 (the optimum): minimise the objective level ``t`` (``γ`` of an H∞ objective,
``ν²`` of an H2 objective) subject to every specification's LMI, non-strict.

Stage 2 (the delivered controller): the objective held at a level above the optimum, every
LMI strict by a margin relative to its size at the stage-1 solution, and
``[[Y, κI], [κI, X]] ⪰ 0`` with ``κ`` maximised (at most ``kappa_max``; ``X, Y ⪯ τI``
keeps the program bounded). ``eig(X Y) ≥ κ²`` keeps ``I − X Y`` far from singular, the
division the controller recovery makes (:mod:`.recovery`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np

from ...errors import SolverError
from ...systems import PlantBlocks
from ..conic import solve_cvxpy
from . import sgc
from .bound import dual_lower_bound
from .specs import H2, ChannelBlocks

__all__ = ["StageResult", "build_lmis", "solve_optimum", "solve_controller"]


@dataclass(frozen=True)
class StageResult:
    """One solved stage: the objective level ``t``, the variables, the relative
    infeasibility of the solution (largest ``max(0, −λ_min(sign·M))/max(1, ‖M‖)`` over
    the LMIs ``M``: the solver's accuracy, as the solution itself shows it), whether its
    Lyapunov matrix is positive semidefinite relative to its own size (``definite``:
    else the solution certifies nothing, however small its residual) and the solver's figures."""

    level: float
    values: dict[str, np.ndarray]
    residual: float
    kappa: float | None
    stats: dict[str, Any] = field(default_factory=dict)
    definite: bool = True
    #: ``() -> (bound or None, log)``: a certified lower bound on the program's optimum
    #: from this solve's duals (:mod:`.bound`), computed on demand
    lower_bound: Callable[[], tuple[float | None, dict[str, Any]]] | None = field(
        default=None, repr=False, compare=False)


def make_variables(form: str, b: PlantBlocks):
    """``form="full"``: the SGC variables; ``"feedforward"``: ``(Y, Ĉ, D̂)`` only."""
    make = sgc.sgc_variables if form == "full" else sgc.feedforward_variables
    return make(b.n, b.nu, b.ny)


def build_lmis(v, b: PlantBlocks, channels: list[ChannelBlocks],
               levels: list, parts: list[tuple[np.ndarray, np.ndarray]]):
    """Every specification's LMI on the common Lyapunov matrix.

    ``levels[k]`` is the level of ``channels[k]``: ``γ`` (H∞) or ``ν²`` (H2), a number or
    a cvxpy scalar. Returns ``(lmis, extra)``: the :class:`sgc.Lmi` list and the other
    constraints (H2 traces; zero closed-loop feedthrough of continuous H2 channels).
    """
    discrete = bool(b.dt)
    Abar, Pbar = v.loop(b)
    lmis = [sgc.Lmi("lyapunov", (Pbar + Pbar.T) / 2, +1)]
    extra = []
    for k, (ch, level) in enumerate(zip(channels, levels, strict=True)):
        Bbar, Cbar, Dbar = v.channel(b, ch)
        name = f"{k}:{ch.spec.label}"
        if isinstance(ch.spec, H2):
            m = ch.B1.shape[1]
            Z = cp.Variable((m, m), symmetric=True)
            lmis += sgc.h2_lmis(Abar, Pbar, Bbar, Cbar, Dbar, Z, discrete, name)
            extra.append(cp.trace(Z) <= level)
            if not discrete and np.any(ch.D12) and np.any(ch.D21):
                extra.append(ch.D12 @ v.Dh @ ch.D21 == 0)
        else:
            lmis += sgc.hinf_lmis(Abar, Pbar, Bbar, Cbar, Dbar, level, discrete, name)
    for j, (L, M) in enumerate(parts):
        lmis.append(sgc.region_lmi(Abar, Pbar, L, M, f"region {j}"))
    return lmis, extra


def _residual(lmis: list[sgc.Lmi]) -> float:
    worst = 0.0
    for lmi in lmis:
        w = np.linalg.eigvalsh(lmi.sign * np.asarray(lmi.expr.value, dtype=float))
        scale = max(1.0, float(np.max(np.abs(w))))
        worst = max(worst, -float(w[0]) / scale)
    return worst


#: most negative eigenvalue of an accepted Lyapunov matrix, relative to its largest
DEFINITE_TOL = 1e-9


def _definite(lmis: list[sgc.Lmi]) -> bool:
    """Whether the Lyapunov LMI's matrix (the first of ``lmis``) is positive
    semidefinite to :data:`DEFINITE_TOL` relative to its own size (the residual is
    relative to ``max(1, ‖M‖)`` and misses an indefinite matrix of small norm)."""
    M = np.asarray(lmis[0].expr.value, dtype=float)
    w = np.linalg.eigvalsh((M + M.T) / 2)
    return bool(w[0] >= -DEFINITE_TOL * max(float(w[-1]), 0.0) and w[-1] > 0)


def solve_optimum(form: str, b: PlantBlocks, channels: list[ChannelBlocks],
                  constraint_levels: list, parts, solver: str, options: dict[str, Any]
                  ) -> StageResult:
    """Stage 1: the least objective level; ``channels[0]`` is the objective."""
    v = make_variables(form, b)
    t = cp.Variable()
    lmis, extra = build_lmis(v, b, channels, [t] + list(constraint_levels), parts)
    problem = cp.Problem(cp.Minimize(t), [lmi.constraint() for lmi in lmis] + extra)
    stats = solve_cvxpy(problem, solver, options, "multiobjective optimum")
    return StageResult(float(t.value), v.values(), _residual(lmis), None, stats,
                       _definite(lmis), lambda: dual_lower_bound(problem, t))


def solve_controller(form: str, b: PlantBlocks, channels: list[ChannelBlocks], levels: list,
                     parts, solver: str, options: dict[str, Any], *, margin: float,
                     kappa_max: float, tau: float, objective: str = "kappa") -> StageResult:
    """Stage 2: strict LMIs at the given levels (all numbers), ``κ`` maximised.

    An inaccurate iterate is never accepted here (``accept_unknown`` is dropped), nor a
    solution that violates its LMIs by more than 1e-6 relative: SolverError.
    """
    v = make_variables(form, b)
    lmis, extra = build_lmis(v, b, channels, list(levels), parts)
    cons = [lmi.constraint(margin) for lmi in lmis] + extra
    kappa = cp.Variable()
    eye = np.eye(b.n)
    goal = cp.Minimize(0)
    if objective == "kappa" and form == "full":
        cons.append(sgc.coupling_lmi(v, kappa).constraint())
        cons += [kappa <= kappa_max, v.X << tau * eye, v.Y << tau * eye]
        goal = cp.Maximize(kappa)
    elif objective == "kappa":
        cons += [v.Y >> kappa * eye, kappa <= kappa_max, v.Y << tau * eye]
        goal = cp.Maximize(kappa)
    problem = cp.Problem(goal, cons)
    opts = {k: val for k, val in options.items() if k != "accept_unknown"}
    stats = solve_cvxpy(problem, solver, opts, "multiobjective controller")
    residual = _residual(lmis)
    if residual > 1e-6:
        raise SolverError(f"multiobjective controller: the solution violates its LMIs by "
                          f"{residual:.2g} (relative)", status="inaccurate", details=stats)
    kap = None if kappa.value is None else float(kappa.value)
    return StageResult(float(levels[0]), v.values(), residual, kap, stats)
