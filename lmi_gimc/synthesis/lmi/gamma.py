"""Stage 2 of the LMI method: γ_opt, the infimum of the limit-form LMIs.

Rescaling passes from equilibrated coordinates (:func:`_run_passes`), bracketed by
certified bounds (:func:`_upper_bound`, :func:`_lower_bound`), with a γ stage on rescaled
``z`` when γ lies far from 1 (:func:`gamma_opt_scaled`) and one retry with looser
Clarabel tolerances (:func:`gamma_stage`). The package docstring describes the method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import InfeasibleError, SolverError
from ...systems import PlantBlocks
from .. import ipm
from ..conic import (
    DIRECT_CLARABEL,
    SOLVED,
    STRUCTURED_IPM,
    clarabel_retries,
    get_sdp,
    status_error,
    unit_objective,
)
from ..conic import retry as retry_with
from ..duality import repair_duals
from .algebra import basis_mats, basis_pairs, expand_factor, strict_margin, sym
from .structure import LmiData, Structure, plant_structure

__all__ = ["GammaStage", "gamma_stage", "gamma_opt_scaled", "target_level"]


#: Clarabel options of the single retry of the γ_opt passes after a failure.
_RETRY_OPTIONS: dict[str, Any] = {"max_iter": 1000, "tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7,
                                  "tol_feas": 1e-7}


def _gamma_blocks(st: Structure, LR: np.ndarray, LS: np.ndarray,
                  eps: float) -> tuple[list[tuple[np.ndarray, np.ndarray]], int]:
    """Data ``(G0, Gk)`` of the limit-form γ problem in X̃ (``X_u = L X̃ Lᵀ``); nvar.

    Blocks in order: the R-LMI, the S-LMI, the variable-free LMIs, the coupling.
    """
    rR, rS = st.R.r, st.S.r
    ER, ES = basis_mats(rR), basis_mats(rS)
    nr, ns = len(ER), len(ES)
    nvar = nr + ns + 1
    data: list[tuple[np.ndarray, np.ndarray]] = []

    def add(lmi: LmiData, coeffs: np.ndarray | None, offset: int):
        m = lmi.m
        if m == 0:
            return
        G = np.zeros((nvar, m, m))
        if coeffs is not None and len(coeffs):
            G[offset:offset + len(coeffs)] = -coeffs
        G[-1] = -lmi.Psi_g
        data.append((-lmi.Psi_c - strict_margin(eps, lmi.Psi_c, lmi.Psi_g) * np.eye(m), G))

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


def _gamma_structured(st: Structure, LR: np.ndarray, LS: np.ndarray, W: list[np.ndarray],
                      constants: list[np.ndarray]) -> ipm.StructuredSDP:
    """The congruent γ problem of :func:`_gamma_blocks` in the structured form of
    :mod:`lmi_gimc.synthesis.ipm`: the same variables and blocks in the same order, with
    the blocks' constants as given (those of the dense data solved)."""
    blocks: list[ipm.Block] = []
    ws, cs = iter(W), iter(constants)

    def add(lmi: LmiData, group: int | None, L: np.ndarray | None):
        if lmi.m == 0:
            return
        w = next(ws)
        terms = () if group is None else tuple(
            ipm.Term(group, L.T @ K @ w, L.T @ N @ w, -c) for K, N, c in lmi.terms)
        blocks.append(ipm.Block(next(cs), terms, (-(w.T @ lmi.Psi_g @ w))[None]))

    rR, rS = st.R.r, st.S.r
    if rR:
        add(st.R.lmi, 0, LR)
    if rS:
        add(st.S.lmi, 1, LS)
    for lmi in st.R.extra + st.S.extra:
        add(lmi, None, None)
    mC = rR + rS
    if mC:
        w = next(ws)
        ER = np.hstack([LR.T, np.zeros((rR, rS))]) @ w
        ES = np.hstack([np.zeros((rS, rR)), LS.T]) @ w
        terms = tuple(t for t, r in ((ipm.Term(0, ER, ER, 0.5), rR),
                                     (ipm.Term(1, ES, ES, 0.5), rS)) if r)
        blocks.append(ipm.Block(next(cs), terms, np.zeros((1, mC, mC))))
    return ipm.StructuredSDP(((rR,), (rS,)), 1, tuple(blocks))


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


def _equilibrate(st: Structure, iters: int = 8) -> tuple[np.ndarray, np.ndarray,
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
    pairs = [basis_pairs(rR), basis_pairs(rS) + rR]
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


def _gamma_pass(st: Structure, LR: np.ndarray, LS: np.ndarray, W: list[np.ndarray],
                eps: float, solver: str, options: dict, use_cache: bool, *,
                margin: float | list[np.ndarray] = 0.0,
                weights: np.ndarray | None = None) -> dict[str, Any]:
    """One solve of the limit-form γ problem with X_u = L X̃ Lᵀ (R and S) and the block
    congruences W; the result holds the blocks' slacks ``Wᵀ G(x) W`` (``"slacks"``), the
    data solved (``"data"``) and the duals; an unmargined pass on the structured interior
    point also holds its primal-feasible iterates (``"trajectory"``, for
    :func:`_iterate_bound`).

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
        q = unit_objective(nvar) - sum(
            wt * np.trace(Gk, axis1=1, axis2=2) for wt, (_, Gk) in zip(weights, data,
                                                                        strict=True))
    if margin is None or isinstance(margin, float | int) and not margin:
        solved = data
    elif isinstance(margin, float | int):
        solved = [(G0 - margin * np.eye(G0.shape[0]), Gk) for G0, Gk in data]
    else:
        solved = [(G0 - M, Gk) for (G0, Gk), M in zip(data, margin, strict=True)]
    if solver == STRUCTURED_IPM:
        struct = _gamma_structured(st, LR, LS, W, [G0 for G0, _ in solved])
        res = ipm.solve(struct, unit_objective(nvar) if q is None else q,
                        {"trajectory": solved is data})
        res["cached"] = False
    else:
        sdp, cached = get_sdp(sizes, nvar, use_cache, solver)
        res = sdp.solve(solved, solver, options, q)
        res["cached"] = cached
    res["sizes"] = sizes
    res["data"] = data
    if res["x"] is not None:
        x = res["x"]
        res.update(_point(st, x), slacks=[G0 + np.einsum("k,kij->ij", x, Gk)
                                          for G0, Gk in data])
    return res


def _point(st: Structure, x: np.ndarray) -> dict[str, Any]:
    """γ, R̃ and S̃ of a decision vector of the γ problem (in its pass's coordinates)."""
    nr, ns = st.R.r * (st.R.r + 1) // 2, st.S.r * (st.S.r + 1) // 2
    ER, ES = basis_mats(st.R.r), basis_mats(st.S.r)
    return {"gamma": float(x[-1]),
            "Rt": np.einsum("k,kij->ij", x[:nr], ER) if nr else np.zeros((0, 0)),
            "St": np.einsum("k,kij->ij", x[nr:nr + ns], ES) if ns else np.zeros((0, 0))}


def _psd_margin(M: np.ndarray, scale: float) -> float:
    """``λ_min(M)`` over the rounding allowance ``8·m·ε_mach·scale`` (``scale``: a bound on
    the Frobenius norm of the terms M was summed from); > 1 certifies ``M ≻ 0``."""
    if M.size == 0:
        return math.inf
    lam = float(np.linalg.eigvalsh(sym(M))[0])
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


def _original_x(st: Structure, LR, LS, res: dict[str, Any], LR0, LS0) -> np.ndarray:
    """The decision vector of a pass in the variables of the base coordinates
    ``R_u = L_R0 R̂ L_R0ᵀ`` (diagonal L_R0, L_S0)."""
    Ru = LR @ res["Rt"] @ LR.T
    Su = LS @ res["St"] @ LS.T
    r0, s0 = np.diag(LR0), np.diag(LS0)
    Ru = Ru / np.outer(r0, r0)
    Su = Su / np.outer(s0, s0)
    pr, ps = basis_pairs(st.R.r), basis_pairs(st.S.r)
    return np.concatenate([Ru[pr[:, 0], pr[:, 1]], Su[ps[:, 0], ps[:, 1]],
                           [res["gamma"]]])


def _rounding_allowance(data, x: np.ndarray) -> list[float]:
    """Per block, the rounding allowance of :func:`_psd_margin` for ``G0 + Σ x_k G_k``."""
    out = []
    for G0, Gk in data:
        scale = np.linalg.norm(G0) + float(np.abs(x) @ np.linalg.norm(Gk, axis=(1, 2)))
        out.append(8.0 * G0.shape[0] * np.finfo(float).eps * scale)
    return out


def _base_data(st: Structure, base) -> list[tuple[np.ndarray, np.ndarray]]:
    """The γ problem's data in the base (equilibrated) coordinates, computed once per
    :func:`_gamma_opt` (``base`` carries it after the first call). The diagonal
    power-of-two scalings make them an exact transform of the unscaled data, which is
    what the certificates are checked on."""
    if len(base) > 3:
        return base[3]
    LR0, LS0, W0 = base[:3]
    data0, _ = _gamma_blocks(st, LR0, LS0, 0.0)
    return _congruent(data0, W0)


def _upper_bound(st: Structure, LR, LS, W, last: dict[str, Any], base, *, eps: float,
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


def _repaired_dual(data, Z: list[np.ndarray], nvar: int,
                   weights: np.ndarray) -> tuple[float, float, np.ndarray]:
    """Weak-duality lower bound from approximate duals ``Z`` of ``min γ s.t. G_i(x) ⪰ 0``
    (:func:`..duality.repair_duals`: ``Z_i = F_i F_iᵀ`` moved to ``F_i (I + D_i) F_iᵀ``
    so that the dual constraints hold; valid when ``λ_min(I + D) ≥ 0``).
    Returns ``(bound, min_i λ_min(I + D_i), r)``, r the residual left of the dual
    constraints (rounding), which enters as ``Σ_k x_k r_k`` at the optimum x
    (``weights``: the bound on ``|x|`` it is taken with)."""
    parts = [("psd", G0, Gk.reshape(nvar, -1).T, z, G0.shape)
             for (G0, Gk), z in zip(data, Z, strict=True)]
    return repair_duals(parts, unit_objective(nvar), weights, _DUAL_MIN_EIG)


#: least eigenvalue of ``I + D`` of the moved duals for their bound to count
_DUAL_MIN_EIG = 1e-3


def _lower_bound(st: Structure, res: dict[str, Any],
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
    # the residual left enters as Σ x_k r_k: bounded with ten times the pass's solution
    x = _original_x(st, *res["coords"][:2], res, LR0, LS0)
    weights = 10.0 * np.maximum(np.abs(x), 1.0)
    try:
        bound, lam, left = _repaired_dual(data0, Z0, res["x"].size, weights)
    except np.linalg.LinAlgError as err:  # an eigensolver that did not converge
        return None, {"reason": f"dual repair failed: {err}"}
    slack = float(np.abs(left) @ weights)
    # γ ≥ 0: a bound below zero says nothing more than zero does
    log = {"bound": max(bound - slack, 0.0), "min_eig": lam, "residual_term": slack}
    if lam > _DUAL_MIN_EIG:
        return log["bound"], log
    return None, log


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


def _solve_pass(st: Structure, coords, eps: float, solver: str, options: dict,
                use_cache: bool, fallback: bool = True) -> dict[str, Any]:
    """One γ pass in ``coords = (L_R, L_S, W)``; a pass that the structured interior
    point does not finish is solved by Clarabel (``fallback``: the first pass of a run,
    or a small problem; elsewhere the run ends with the passes it has, since Clarabel
    takes minutes per pass at the sizes that use the interior point), and one that
    Clarabel does not finish is retried with its own equilibration toggled, a larger
    static regularisation, then a shorter step (each rescued passes of population
    problems, see docs/lmi.md)."""
    res = _gamma_pass(st, *coords, eps, solver, options, use_cache)
    if res["x"] is None and solver == STRUCTURED_IPM and fallback:  # again, on Clarabel
        res = {**_gamma_pass(st, *coords, eps, DIRECT_CLARABEL, options, use_cache),
               "fallback": res["report"]}
        solver = DIRECT_CLARABEL
    if res["x"] is None and solver == DIRECT_CLARABEL:
        again, extra = retry_with(
            lambda opts: _gamma_pass(st, *coords, eps, solver, opts, use_cache), options,
            clarabel_retries(options, {"max_step_fraction": 0.95}),
            lambda r: r["x"] is not None)
        if again is not None:
            again["retry_options"] = extra
            return {**again, "coords": coords}
    return {**res, "coords": coords}



#: γ problems up to this many variables fall back to Clarabel on every failed pass
_FALLBACK_MAX_VARS = 300


def _pass_size(st: Structure) -> int:
    return st.R.r * (st.R.r + 1) // 2 + st.S.r * (st.S.r + 1) // 2 + 1


def _rescaled(res: dict[str, Any], congruence: bool, floor: float):
    """Coordinates of the next pass: the solution's expanding directions at 1, in the
    variables and (``congruence``) in each block's slack."""
    LR, LS, W = res["coords"]
    if congruence:
        W = [w @ np.linalg.inv(expand_factor(sl, floor))
             for w, sl in zip(W, res["slacks"], strict=True)]
    if LR.size:
        LR = LR @ expand_factor(res["Rt"], floor)
    if LS.size:
        LS = LS @ expand_factor(res["St"], floor)
    return LR, LS, W


def _pass_record(res: dict[str, Any]) -> dict[str, Any]:
    return {"gamma": res.get("gamma"), "status": res["status"],
            "compile_time": res["compile_time"], "solve_time": res["solve_time"],
            "cached": res["cached"], **{f"solver_{k}": v for k, v in res["report"].items()}}


def _run_passes(st: Structure, base, *, congruence: bool, max_passes: int,
                pass_rtol: float, first: dict[str, Any] | None = None,
                **kw) -> dict[str, Any]:
    """Rescaling passes from the base coordinates until γ changes by ≤ ``pass_rtol``
    relative, or lies that close above the certified lower bound of a pass
    (:func:`_lower_bound`), or a pass fails. A pass further below a certified lower
    bound (its own or an earlier one) than ``max(pass_rtol, 1e-6)`` relative is not
    feasible: it is not used, and the run goes on from its coordinates the first time
    and ends the second. ``first``: the first
    pass of an earlier run, which solved the same problem (the base coordinates), taken
    instead of solving it again."""
    passes: list[dict[str, Any]] = []
    solved: list[dict[str, Any]] = []
    lower, res, coords, below, solved_first = None, {}, base[:3], False, None
    for _ in range(max_passes):
        if first is not None and not passes:
            res = dict(first)
            passes.append({**_pass_record(res), "reused": True,
                           "note": "the first run's first pass"})
            bound = res["lower_bound"]
        else:
            try:
                res = _solve_pass(st, coords, **kw, fallback=not solved
                                  or _pass_size(st) <= _FALLBACK_MAX_VARS)
            except SolverError as err:
                if not solved:
                    raise
                passes.append({"status": err.status,
                               "note": f"solver failed ({err}): stopped"})
                break
            passes.append(_pass_record(res))
            if res["x"] is None or res["status"] not in SOLVED:
                passes[-1]["note"] = "no solution: stopped"
                break
            bound, _ = _lower_bound(st, res, base)
            res["lower_bound"] = bound
        solved_first = solved_first or res
        passes[-1]["lower_bound"] = bound
        gam = res["gamma"]
        if bound is not None:
            lower = bound if lower is None else max(lower, bound)
        # further below a certified lower bound (its own or an earlier pass's) than the
        # passes' tolerance: infeasible beyond the solver's tolerance; not used, and its
        # coordinates serve the next pass, once
        if lower is not None and gam < lower - _pass_floor(pass_rtol) * abs(lower):
            if below:
                passes[-1]["note"] = "below the certified lower bound: stopped"
                break
            passes[-1]["note"] = "below the certified lower bound: not used"
            below = True
            coords = _rescaled(res, congruence, 1e-2)
            continue
        res["index"] = len(passes) - 1
        solved.append(res)
        tol = pass_rtol * abs(gam)
        # next to the certified lower bound, not below it (a pass below it has no
        # certified upper bound near: the next pass may give one)
        if len(solved) > 1 and solved[-2]["gamma"] - gam <= tol or (
                lower is not None and -1e-9 * abs(lower) <= gam - lower <= tol):
            passes[-1]["note"] = "converged"
            break
        coords = _rescaled(res, congruence, 1e-2)
    return {"passes": passes, "solved": solved, "lower": lower, "last": res,
            "first": solved_first}


def _pass_floor(pass_rtol: float) -> float:
    """The passes' relative tolerance: ``max(pass_rtol, 1e-6)``."""
    return max(pass_rtol, 1e-6)


def _select(solved: list[dict[str, Any]], pass_rtol: float,
            lower: float | None = None) -> tuple[dict[str, Any], float]:
    """The pass whose γ is reported, and the accuracy the passes suggest when no bound is
    certified: the lowest acceptable pass (:func:`_acceptable`; an "optimal_inaccurate"
    one only when a neighbouring acceptable pass confirms it to ``max(10·pass_rtol,
    1e-5)``), with ``max(|primal − dual|, change to its neighbours, distance down to the
    lowest unconfirmed acceptable pass, max(pass_rtol, 1e-6)·γ)``."""
    confirm_rtol = max(10.0 * pass_rtol, 1e-5)
    if lower is not None:  # a pass further below a certified lower bound than the
        # passes' tolerance is not feasible
        floor = _pass_floor(pass_rtol) * abs(lower)
        solved = [r for r in solved if r["gamma"] >= lower - floor] or solved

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
    acc = max(_gap(best), change, spread, _pass_floor(pass_rtol) * abs(best["gamma"]))
    return best, acc


def _least_allowance(st: Structure, solved: list[dict[str, Any]], base) -> dict[str, Any]:
    """The solved pass whose solution has the least rounding allowance in the base
    coordinates (the margins of :func:`_upper_bound` are four of those allowances; the
    passes after the first let R and S grow along directions γ does not see)."""
    LR0, LS0 = base[:2]
    data0 = _base_data(st, base)
    return min(solved, key=lambda r: max(_rounding_allowance(
        data0, _original_x(st, *r["coords"][:2], r, LR0, LS0))))


def _run_upper(st: Structure, run: dict[str, Any], base, lower: float | None,
               bounds: dict, ulogs: list, kw, final: bool, least_candidate: float
               ) -> float | None:
    """The upper bound of a run: the least of :func:`_iterate_bound` over its passes when
    that is enough — the bracket within 1e-5 relative, or its upper side no wider than
    its lower side (measured from ``least_candidate``, the least γ of the runs'
    candidates so far, or the run's candidate if lower) when no tighter upper bound could
    spare a further run (the run is the ``final`` one, or the lower side alone exceeds
    1e-5). Else :func:`_upper_bound` from the run's candidate, enough when the upper side
    (from that candidate) is no wider than the lower, by the rule above if the iterates'
    bound is still the lesser; else also from the pass of :func:`_least_allowance`.
    ``bounds`` holds the bounds found so far, by the coordinates of the pass they come
    from (a second run's first pass shares the first run's); ``ulogs`` gets an entry
    ``{"iterates": True, "gamma": ...}`` when the bound returned is the iterates'."""
    def bound_from(r):
        key = id(r["coords"])
        if key not in bounds:
            bounds[key], ulog = _upper_bound(st, *r["coords"], r, base, **kw)
            ulogs.append(ulog)
        return bounds[key]

    def iterates_of(r):
        key = ("iterates", id(r["coords"]))
        if key not in bounds:
            bounds[key] = _iterate_bound(st, r, base)
        return bounds[key]

    cand = run["candidate"]
    if cand is None:
        return None
    g = cand["gamma"]

    def enough(u, ref, spare_run: bool):  # a tighter upper bound would not narrow the
        # accuracy (nor, with ``spare_run``, spare a further run); sides from ``ref``
        if lower is None or u is None:
            return False
        spare = spare_run and not final and ref - lower <= 1e-5 * abs(ref)
        return _narrow(lower, u) or (not spare and u - ref <= ref - lower)
    u_it = _least_of(*(iterates_of(r) for r in run["solved"]))
    run["upper_from_iterates"] = enough(u_it, min(g, least_candidate), True)
    if run["upper_from_iterates"]:
        u = u_it
    else:
        u = _least_of(u_it, bound_from(cand))
        if not enough(u, g, u_it is not None and u == u_it):
            u = _least_of(u, bound_from(_least_allowance(st, run["solved"], base)))
    entry = {"iterates": True, "gamma": u}
    if u is not None and u == u_it and entry not in ulogs:
        ulogs.append(entry)
    return u


def _iterate_bound(st: Structure, res: dict[str, Any], base) -> float | None:
    """A certified upper bound on the infimum from the interior-point iterates of a pass
    (``res["trajectory"]``, in its coordinates; none from Clarabel): γ of the last
    iterate whose blocks, evaluated on the data in the original variables, are positive
    definite beyond the rounding allowance (:func:`_slack_margin` > 1, the certificate
    of :func:`_upper_bound`), found by bisection on the assumption that the iterates that
    pass are a prefix of the trajectory, along which γ falls (the last ones, near the
    optimum, lie closer to the boundary than the rounding; where the assumption fails
    the value is still that of a certified iterate, not necessarily the least); None
    without one."""
    traj = res.get("trajectory") or []
    LR0, LS0 = base[:2]
    data0 = _base_data(st, base)

    def certified(i):
        x0 = _original_x(st, *res["coords"][:2], _point(st, traj[i]), LR0, LS0)
        return _slack_margin(data0, x0) > 1.0

    good, bad = -1, len(traj)
    while bad - good > 1:
        mid = (good + bad) // 2
        good, bad = (mid, bad) if certified(mid) else (good, mid)
    return float(traj[good][-1]) if good >= 0 else None


def _narrow(lower: float | None, upper: float | None) -> bool:
    """Is the bracket within 1e-5 relative (no further run, no tighter bound needed)?"""
    return lower is not None and upper is not None and upper - lower <= 1e-5 * abs(upper)


def _least_of(*values: float | None) -> float | None:
    """The least of the values that are not None (None without one)."""
    return min((v for v in values if v is not None), default=None)


def _least_candidate(runs: list[dict[str, Any]]) -> float:
    """The least γ of the runs' candidates (inf without one)."""
    return min((r["candidate"]["gamma"] for r in runs if r["candidate"]), default=math.inf)


def _certified_candidate(cands: list[dict[str, Any]], lower: float, upper: float,
                         rtol: float) -> dict[str, Any]:
    """The candidate reported inside the certified ``[lower, upper]``: the lowest one
    that lies in it, or at most ``rtol`` relative below it (a pass's γ is that of a
    primal point, feasible to the solver's tolerance, so it errs upward, and below the
    bound by that tolerance at most), else the candidate of the run whose own bracket is
    narrowest."""
    slack = 1e-12 * abs(upper)
    inside = [run["candidate"] for run in cands
              if lower - rtol * abs(lower) <= run["candidate"]["gamma"] <= upper + slack]
    if inside:
        return min(inside, key=lambda r: r["gamma"])
    return min(cands, key=lambda run: (run["upper"] if run["upper"] is not None
                                       else math.inf) - (run["lower"] if run["lower"]
                                                         is not None else -math.inf)
               )["candidate"]


def _gamma_opt(st: Structure, *, eps: float, solver: str, options: dict, use_cache: bool,
               max_passes: int, pass_rtol: float, n_runs: int = 2) -> dict[str, Any]:
    """γ_opt by the limit form and rescaling passes, bracketed by certified bounds (see
    the module docstring and docs/lmi.md).

    Passes start from equilibrated coordinates (:func:`_equilibrate`) and rescale the
    variables and the blocks' slacks; when the certified bounds are not within 1e-5
    relative, a second run rescales the variables only (its first pass is the first
    run's; ``n_runs = 1``: no second run). Each run's candidate is its last acceptable
    pass (:func:`_acceptable`), and its upper bound that of :func:`_run_upper`; γ_opt is a
    candidate (:func:`_certified_candidate`) clipped into ``[lower, upper]``, and the accuracy its
    distance to the farther bound (at least ``max(pass_rtol, 1e-6)·γ``). Without both
    bounds the passes' own estimate (:func:`_select`) is used, widened to any bound
    there is."""
    base = _equilibrate(st)
    base = (*base, _base_data(st, base))
    kw = dict(eps=eps, solver=solver, options=options, use_cache=use_cache)
    runs, lower, upper, ulogs = [], None, None, []
    bounds: dict = {}
    for congruence in (True, False)[:n_runs]:
        first = runs[0]["first"] if runs else None
        run = _run_passes(st, base, congruence=congruence, max_passes=max_passes,
                          pass_rtol=pass_rtol, first=first, **kw)
        runs.append(run)
        if run["lower"] is not None:
            lower = run["lower"] if lower is None else max(lower, run["lower"])
        run["candidate"] = next((r for r in reversed(run["solved"]) if _acceptable(r)),
                                run["solved"][-1] if run["solved"] else None)
        run["upper"] = _run_upper(st, run, base, lower, bounds, ulogs, kw,
                                  final=len(runs) == n_runs,
                                  least_candidate=_least_candidate(runs))
        if run["upper"] is not None:
            upper = run["upper"] if upper is None else min(upper, run["upper"])
        if _narrow(lower, upper):
            break
    if len(runs) > 1 and runs[0].get("upper_from_iterates") and not _narrow(lower, upper):
        runs[0]["upper"] = _run_upper(st, runs[0], base, lower, bounds, ulogs, kw,
                                      final=True, least_candidate=_least_candidate(runs))
        upper = _least_of(*(r["upper"] for r in runs))
    solved = [r for run in runs for r in run["solved"]]
    certified = lower is not None and upper is not None and lower <= upper * (1 + 1e-12)
    floor = _pass_floor(pass_rtol)
    cands = [run for run in runs if run["candidate"] is not None]
    if certified and cands:
        best = _certified_candidate(cands, lower, upper, floor)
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
            raise status_error(last, "gamma_opt LMI", solver)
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


#: γ_opt below this fraction of ‖z‖'s coefficients is zero to working precision
_ZERO_RTOL = 1e-10


def gamma_opt_scaled(b: PlantBlocks, st: Structure, discrete: bool,
                      **kw) -> dict[str, Any]:
    """:func:`_gamma_opt`, repeated with ``z`` scaled by a power of two near ``1/γ``
    (``γ`` the certified lower bound, else γ_opt) when γ_opt lies outside [1e-2, 1e2] or
    its bounds are not certified: the ``−γI`` blocks are then of the size of the rest of
    the data (γ_opt 1.7e4 of an unstable plant: passes from 1.3e3 to 1.74e4 and no
    certified upper bound unscaled). The better result is kept (certified first, then
    the narrower bracket), in the units of the original ``z``. A γ below
    :data:`_ZERO_RTOL` of the size of z's coefficients is not rescaled: it is zero to
    working precision, and scaling z by ~1/γ would make rounding noise look like a
    certified optimum (campaign draw 100036: 6.6e-26 → a "certified" 3.1e-17 ± 3e-23
    where the infimum is 0)."""
    g = _gamma_opt(st, **kw)
    ref = g["bounds"]["lower"] if g["bounds"]["lower"] else g["gamma"]
    if g["certified"] and 1e-2 <= abs(g["gamma"]) <= 1e2 or not ref or ref <= 0:
        return g
    z_size = max(float(np.linalg.norm(M)) for M in (b.C1, b.D11, b.D12))
    if ref <= _ZERO_RTOL * z_size:
        return g  # γ_opt = 0 to working precision: no scaling of z resolves it
    zs = 2.0 ** round(-math.log2(ref))
    bz = PlantBlocks(b.A, b.B1, b.B2, zs * b.C1, b.C2, zs * b.D11, zs * b.D12, b.D21,
                     b.D22, b.dt)
    try:
        g2 = _gamma_opt(plant_structure(bz, discrete), **kw)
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


@dataclass(frozen=True)
class GammaStage:
    """γ_opt of a design plant: ``result`` of :func:`gamma_opt_scaled` (``gamma``,
    ``accuracy``, ``passes``, ``bounds``, ...), ``retry`` (None, or the first failure and
    the options of the retry) and the solver ``options`` the later stages use."""

    result: dict[str, Any]
    retry: dict[str, Any] | None
    options: dict[str, Any]


def gamma_stage(b: PlantBlocks, st: Structure, discrete: bool, *, solver: str,
                solver_key: str, options: dict[str, Any], use_cache: bool,
                max_passes: int, pass_rtol: float, n_runs: int = 2) -> GammaStage:
    """γ_opt by :func:`gamma_opt_scaled`, retried once with :data:`_RETRY_OPTIONS` when
    Clarabel (``solver``) fails; the LMIs are non-strict (margin 0: γ_opt is an infimum).

    ``solver_key`` is the solver slot of :func:`lmi_gimc.synthesis.conic.get_sdp`.
    """
    common = dict(solver=solver_key, options=options, use_cache=use_cache)
    g_kw = dict(eps=0.0, max_passes=max_passes, pass_rtol=pass_rtol, n_runs=n_runs)
    try:
        return GammaStage(gamma_opt_scaled(b, st, discrete, **g_kw, **common), None, options)
    except InfeasibleError:
        raise
    except SolverError as err:
        if solver != "CLARABEL" or err.status == "degenerate":
            raise
        # looser stopping tolerances and more iterations: a pass that stalled usually
        # ends "optimal" then; the accuracy stated is still the measured primal-dual gap
        opts = dict(options)
        opts.update(_RETRY_OPTIONS)
        opts["max_iter"] = max(int(options.get("max_iter", 400)) * 2,
                               _RETRY_OPTIONS["max_iter"])
        retry = {"first_error": str(err), "first_status": err.status, "options": opts}
        key = DIRECT_CLARABEL if solver_key == STRUCTURED_IPM else solver_key
        g = gamma_opt_scaled(b, st, discrete, **g_kw,
                             **{**common, "options": opts, "solver": key})
        # the controller stage faces the same numerics: it uses the retry options too
        return GammaStage(g, retry, opts)


def target_level(g: dict[str, Any], gamma: float | None, backoff: float) -> float:
    """The level ``γ_b`` the controller is designed for: ``(1 + backoff)·γ_opt``, or the
    explicit ``gamma`` (:class:`InfeasibleError` below γ_opt minus its accuracy)."""
    gamma_opt = g["gamma"]
    if gamma is None:
        return (1.0 + backoff) * gamma_opt
    if gamma < gamma_opt - g["accuracy"]:
        raise InfeasibleError(
            f"gamma={gamma:.6g} is below the optimum gamma_opt={gamma_opt:.6g} "
            f"(accuracy {g['accuracy']:.2g}): no controller achieves it",
            status="infeasible", details={"gamma_opt": gamma_opt},
            hint=f"gamma >= {gamma_opt * (1 + backoff):.6g}, or gamma=None")
    return gamma
