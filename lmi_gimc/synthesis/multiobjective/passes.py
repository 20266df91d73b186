"""Rescaling passes: the optimum of the SGC program in coordinates of its own solution.

An interior-point solver stops short of an infimum that is approached only as the
Lyapunov variables grow without bound or become singular, and a plant whose states span
decades of time scales gives LMIs with badly scaled data. After each solve the plant is
brought to the coordinates ``x = T x̃`` in which that solution is close to the identity,
and the program is solved again; a state similarity leaves every closed-loop norm, every
pole and the controller's input–output map unchanged, and changes the LMIs only by a
congruence (``Y → T⁻¹ Y T⁻ᵀ``, ``X → Tᵀ X T``). The passes stop when the optimum improves by
less than ``pass_rtol`` relative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...errors import SolverError
from ...systems import PlantBlocks
from . import program
from .specs import channel_blocks

__all__ = ["similar", "rescaling", "PassesResult", "optimum_passes", "RESIDUAL_TOL"]

#: largest relative LMI violation of a stage-1 solution that is accepted (an inaccurate
#: iterate below it is a valid optimum to that accuracy; above it, its level is not one)
RESIDUAL_TOL = 1e-6


def similar(b: PlantBlocks, T: np.ndarray) -> PlantBlocks:
    """The plant in coordinates ``x = T x̃``: ``(T⁻¹AT, T⁻¹B1, T⁻¹B2, C1T, C2T)``."""
    Ti = np.linalg.inv(T)
    return PlantBlocks(Ti @ b.A @ T, Ti @ b.B1, Ti @ b.B2, b.C1 @ T, b.C2 @ T, b.D11, b.D12,
                       b.D21, b.D22, b.dt)


def _factor(M: np.ndarray, floor_rel: float) -> np.ndarray:
    """Symmetric ``R`` with ``R² = V max(Λ, floor) Vᵀ`` (``M = V Λ Vᵀ``): the solution's
    directions normalised to 1, those far below the largest only down to the floor."""
    w, V = np.linalg.eigh((M + M.T) / 2)
    floor = max(floor_rel * float(np.max(w)), 1e-300)
    return (V * np.sqrt(np.maximum(w, floor))) @ V.T


def rescaling(form: str, values: dict[str, np.ndarray], floor_rel: float = 1e-2) -> np.ndarray:
    """The state transformation ``T`` of the next pass.

    Feedforward form: ``T = Y^½`` (floored), so ``Ỹ ≈ I``. Full form: the contragredient
    balancing of ``(X, Y)`` (``Tᵀ X T = T⁻¹ Y T⁻ᵀ = Σ``, ``Σ² = eig(XY)``), floored.
    """
    R = _factor(values["Y"], floor_rel)
    if form != "full":
        return R
    w, U = np.linalg.eigh(R @ values["X"] @ R)
    floor = max(floor_rel * float(np.max(w)), 1e-300)
    sig = np.sqrt(np.maximum(w, floor))
    return R @ U / np.sqrt(sig)[None, :]


def transform_values(form: str, values: dict[str, np.ndarray], T: np.ndarray
                     ) -> dict[str, np.ndarray]:
    """The Lyapunov variables of ``values`` in the coordinates ``x = T x̃``:
    ``Ỹ = T⁻¹ Y T⁻ᵀ`` and, in the full form, ``X̃ = Tᵀ X T``."""
    Ti = np.linalg.inv(T)
    out = {"Y": Ti @ values["Y"] @ Ti.T}
    if form == "full":
        out["X"] = T.T @ values["X"] @ T
    return out


@dataclass(frozen=True)
class PassesResult:
    """The lowest optimum of the passes and the coordinates of the controller stage.

    ``stage`` is the stage-1 solution with the lowest optimum; ``coordinates`` two plants
    for the controller stage, each with the Lyapunov variables of that solution in its
    coordinates: the plant in which the solution is close to the identity, then the plant
    it was solved for. ``levels`` is the optimum of every pass (γ or ν²). ``lower`` is
    the certified lower bound from the duals of the best pass (:mod:`.bound`), None when
    they give none; ``lower_log`` says how it was found or why not.
    """

    stage: program.StageResult
    coordinates: tuple[tuple[PlantBlocks, dict[str, np.ndarray]], ...]
    levels: tuple[float, ...]
    solve_time: float
    total_time: float
    lower: float | None = None
    lower_log: dict = field(default_factory=dict)


def _pass(form, bk, specs, constraint_levels, parts, solver, options):
    """One stage-1 solve in the coordinates of ``bk``: ``(result, error)``.

    ``result`` is None when the solver failed; a result whose Lyapunov matrix is
    indefinite (:data:`program.DEFINITE_TOL`), or whose solution violates its LMIs by more than
    :data:`RESIDUAL_TOL`, comes with an error (its variables can still guide a
    rescaling, its level is not an optimum: such a solution certifies no level).
    """
    chans = [channel_blocks(s, bk) for s in specs]
    try:
        res = program.solve_optimum(form, bk, chans, constraint_levels, parts, solver, options)
    except SolverError as err:
        return None, err
    if not res.definite:
        return res, SolverError(
            "multiobjective optimum: the solver's Lyapunov matrix is indefinite",
            status="inaccurate", details=dict(res.stats), hint="solver_options, or solver='SCS'")
    if res.residual > RESIDUAL_TOL:
        return res, SolverError(
            f"multiobjective optimum: the solver's solution violates its LMIs by "
            f"{res.residual:.2g} (relative)", status="inaccurate", details=dict(res.stats),
            hint="solver_options, or solver='SCS'")
    return res, None


def _key(res: program.StageResult) -> tuple[int, float]:
    """Order of preference: accurate solutions first (an inaccurate iterate can sit below
    the infimum by far more than its LMI residual suggests), then the lower level."""
    return (0 if res.stats["status"] == "optimal" else 1, res.level)


def optimum_passes(form: str, b: PlantBlocks, specs, constraint_levels: list, parts,
                   solver: str, options: dict, *, max_passes: int, pass_rtol: float
                   ) -> PassesResult:
    """Stage 1 repeated in rescaled coordinates; the lowest accurate optimum is kept.

    A pass that fails, or does not improve on the best (:func:`_key`), is repeated from
    the best solution with a gentler rescaling (floor 10× higher, up to a scalar
    normalisation); an inaccurate first solution is used once to rescale the plant.
    ``levels`` records the level of every pass whose solution meets its LMIs.
    """
    best, best_b, levels = None, b, []
    solve_time = total_time = 0.0
    bk, floor, guess = b, 1e-2, None
    for _ in range(max_passes):
        res, err = _pass(form, bk, specs, constraint_levels, parts, solver, options)
        if res is not None:
            solve_time += res.stats["solve_time"]
            total_time += res.stats["total_time"]
        if err is not None and best is None and res is not None and guess is None:
            guess = res  # an inaccurate first solution: only its coordinates are used
            bk = similar(bk, rescaling(form, res.values, floor))
            continue
        if err is None:
            levels.append(res.level)
        if err is not None or (best is not None and _key(res) >= _key(best)):
            if best is None:
                raise err
            floor *= 10
            if floor > 1:
                break
            bk = similar(best_b, rescaling(form, best.values, floor))
            continue
        gain = math.inf if best is None or _key(best)[0] else best.level - res.level
        best, best_b = res, bk
        if gain <= pass_rtol * abs(res.level):
            break
        bk = similar(bk, rescaling(form, res.values, floor))
    if best is None:
        raise SolverError("multiobjective optimum: no pass gave an accurate solution",
                          status="inaccurate", hint="solver_options, or solver='SCS'")
    T = rescaling(form, best.values)
    raw = {k: v for k, v in best.values.items() if k in ("X", "Y")}
    coords = ((similar(best_b, T), transform_values(form, best.values, T)), (best_b, raw))
    lower, log = best.lower_bound() if best.lower_bound else (None, {"reason": "no duals"})
    return PassesResult(best, coords, tuple(levels), solve_time, total_time, lower, log)
