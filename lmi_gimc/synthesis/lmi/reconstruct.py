"""Stage 3 of the LMI method: a controller at one level γ of the homotopy.

Two routes (the package docstring gives the maths): full information with an exact
disturbance estimate (``"df"``; ``"oe"`` its dual) and the elimination form (``"rs"``:
balanced ``(R, S)``, then the controller LMI at the closed-loop Lyapunov matrix).
:func:`controller_problem` fixes the data of the stage, :func:`level_step` solves one
level and returns a :class:`Level` (or the reason of a failure), :func:`verify_level`
verifies a level's controller on the original plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla

from ...errors import SolverError, SystemError_
from ...systems import PlantBlocks, statespace
from .. import ipm
from ..conic import (
    DIRECT_CLARABEL,
    SOLVED,
    STRUCTURED_IPM,
    clarabel_retries,
    get_sdp,
    unit_objective,
)
from ..conic import retry as retry_with
from ..result import verify_controller
from .algebra import (
    affine_coefficients,
    basis_mats,
    basis_pairs,
    batch_block,
    cond_psd,
    similar_plant,
    spectral_norm,
    sqrt_factor,
    strict_margin,
    sym,
    sym_from,
    transpose_plant,
)
from .structure import DesignPlant, LmiData, Scaling, lmi_level0

__all__ = ["Level", "ControllerProblem", "Walk", "controller_problem", "level_step",
           "verify_level", "level_failure"]


#: Largest controller-stage SDP (decision variables) retried with the complete sparsity
#: pattern after a failure (see :func:`_solve_affine`): n = 12 FI steps have ~110.
_PATTERN_RETRY_MAX_VARS = 200


#: Fraction of its distance to γ_opt by which a homotopy step is designed inside its level.
_INNER = 0.05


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
    if solver == STRUCTURED_IPM:  # a step without a structured form
        solver = DIRECT_CLARABEL
    sdp, cached = get_sdp(sizes, nvar, use_cache, solver)
    retry = (solver in (DIRECT_CLARABEL, "CLARABEL")
             and options.get("input_sparse_dropzeros", False)
             and nvar <= _PATTERN_RETRY_MAX_VARS)
    try:
        res = sdp.solve(blocks, solver, options)
    except SolverError:
        if not retry:
            raise
        res = {"x": None, "status": "solver_error"}
    if retry and (res["x"] is None or res["status"] not in SOLVED):
        res = sdp.solve(blocks, solver, {**options, "input_sparse_dropzeros": False})
        res["pattern_retry"] = True
    if solver == DIRECT_CLARABEL and (res["x"] is None or res["status"] not in SOLVED):
        again, extra = retry_with(lambda opts: sdp.solve(blocks, solver, opts), options,
                                  clarabel_retries(options),
                                  lambda r: r["x"] is not None and r["status"] in SOLVED)
        if again is not None:
            res = {**again, "retry_options": extra}
    res["cached"] = cached
    return res


#: the structured interior point's gap tolerances in the controller stage (its solutions
#: serve as points, and every controller built from them is verified)
_CONTROLLER_IPM = {"tol_gap_rel": 1e-6, "tol_gap_abs": 1e-8}


def _solve_either(blocks, structured: ipm.StructuredSDP, nvar: int, solver: str,
                  options: dict, use_cache: bool) -> dict[str, Any]:
    """``solver=STRUCTURED_IPM``: the structured interior point on ``structured`` (any
    primal feasible end is a solution: the controller stage uses ``x`` only, and its
    controllers are verified), and Clarabel on the dense ``blocks`` when it does not end
    solved (at every size: a controller stage without a solve fails its level;
    ``"fallback"`` holds the interior point's report); else :func:`_solve_affine`."""
    if solver != STRUCTURED_IPM:
        return _solve_affine(blocks, nvar, solver, options, use_cache)
    res = ipm.solve(structured, unit_objective(nvar), {"primal_only": True, **_CONTROLLER_IPM})
    if res["x"] is not None and res["status"] in SOLVED:
        res["cached"] = False
        return res
    return {**_solve_affine(blocks, nvar, DIRECT_CLARABEL, options, use_cache),
            "fallback": res["report"]}


def _rs_structured(R0: LmiData, S0: LmiData, n: int, blocks, margin_mode: bool
                   ) -> ipm.StructuredSDP:
    """The (R̂, Ŝ) problem of :func:`_rs_step` (``blocks`` its dense data) in structured
    form: the same constants, the LMIs' terms, the coupling's embeddings, the trace row."""
    out = []
    for group, lmi, (G0, _) in ((0, R0, blocks[0]), (1, S0, blocks[1])):
        D = np.eye(lmi.m)[None] if margin_mode else np.zeros((1, lmi.m, lmi.m))
        out.append(ipm.Block(G0, tuple(ipm.Term(group, K, N, -c) for K, N, c in lmi.terms),
                             D))
    top = np.hstack([np.eye(n), np.zeros((n, n))])
    bottom = np.hstack([np.zeros((n, n)), np.eye(n)])
    out.append(ipm.Block(blocks[2][0], (ipm.Term(0, top, top, 0.5),
                                        ipm.Term(1, bottom, bottom, 0.5)),
                         np.zeros((1, 2 * n, 2 * n))))
    out.append(ipm.Block(blocks[3][0], (), np.zeros((1, 1, 1)), dense=blocks[3][1]))
    return ipm.StructuredSDP(((n,), (n,)), 1, tuple(out))


def _fi_structured(h: PlantBlocks, G0: np.ndarray, rho: float) -> ipm.StructuredSDP:
    """The continuous full-information problem of :func:`_fi_step` in structured form
    (variables R̂, Ŵ, L, τ; the BRL block in the layout ``[x, z, w]`` with constant
    ``G0``, the trust region, and ``‖[Ŵ, L]‖₂ ≤ τ`` as a PSD block)."""
    n, nw, nu, nz = h.n, h.nw, h.nu, h.nz
    m = n + nz + nw
    left = np.eye(n, m)
    KR = np.hstack([h.A.T, h.C1.T, np.zeros((n, nw))])
    KU = np.hstack([h.B2.T, h.D12.T, np.zeros((nu, nw))])
    brl = (ipm.Term(0, KR, left, -1.0), ipm.Term(1, KU, left, -1.0),
           ipm.Term(2, KU, np.eye(nw, m, n + nz), -1.0))
    k = nu + n + nw
    norm = (ipm.Term(1, np.eye(nu, k), np.eye(n, k, nu), 1.0),
            ipm.Term(2, np.eye(nu, k), np.eye(nw, k, nu + n), 1.0))
    blocks = (ipm.Block(G0, brl, np.zeros((1, m, m))),
              ipm.Block(-rho * np.eye(n), (ipm.Term(0, np.eye(n), np.eye(n), 0.5),),
                        np.zeros((1, n, n))),
              ipm.Block(np.zeros((k, k)), norm, np.eye(k)[None]))
    return ipm.StructuredSDP(((n,), (nu, n), (nu, nw)), 1, blocks)


def _fi_step(b: PlantBlocks, gamma: float, G: np.ndarray, rho: float, discrete: bool, *,
             eps: float, solver: str, options: dict, use_cache: bool) -> dict[str, Any]:
    """Full-information LMI ``u = F x + L w`` at γ in coordinates ``x = G x̂``.

    Variables R̂ (Lyapunov, dual form), Ŵ = F̂ R̂, L and τ; minimise τ with
    ``‖[Ŵ, L]‖₂ ≤ τ`` and the trust region ``R̂ ⪰ ρ I`` (so ``‖F̂‖ ≤ τ/ρ``: a bound on
    the state-feedback gain in the current coordinates).
    """
    h = similar_plant(b, G)
    n, nw, nu, nz = h.n, h.nw, h.nu, h.nz
    nR = n * (n + 1) // 2
    nW, nL = nu * n, nu * nw
    nvar = nR + nW + nL + 1

    def unpack(x):  # x: (K, nvar) -> batches of R, W, L, t
        k = x.shape[0]
        return (sym_from(x[:, :nR], n), x[:, nR:nR + nW].reshape(k, nu, n),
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
            M = batch_block([[-R, AR, Bc, Z((n, nz))],
                         [T(AR), -R, Z((n, nw)), T(CR)],
                         [T(Bc), Z((nw, n)), -gw, T(Dc)],
                         [Z((nz, n)), CR, Dc, -gz]], k)
        else:
            M = batch_block([[AR + T(AR), T(CR), Bc],
                         [CR, -gz, Dc],
                         [T(Bc), T(Dc), -gw]], k)
        return -M

    def trust(x):
        return unpack(x)[0] - rho * np.eye(n)

    def norm(x):
        _, W, L, t = unpack(x)
        WL = np.concatenate([W, L], axis=-1)
        tI = t[:, None, None]
        return batch_block([[tI * np.eye(nu), WL], [T(WL), tI * np.eye(n + nw)]], x.shape[0])

    M0, Mk = affine_coefficients(brl, nvar)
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
        nb = affine_coefficients(norm, nvar)
    blocks = [(M0 - strict_margin(eps, M0) * np.eye(M0.shape[0]), Mk),
              affine_coefficients(trust, nvar), nb]
    if solver == STRUCTURED_IPM and not discrete:
        res = _solve_either(blocks, _fi_structured(h, blocks[0][0], rho), nvar, solver,
                            options, use_cache)
    else:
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
    Lr = np.linalg.cholesky(sym(R))
    w, V = np.linalg.eigh(sym(Lr.T @ S @ Lr))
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
    h = similar_plant(b, G)
    n = h.n
    R0, _ = lmi_level0(h, discrete, "R")
    S0, _ = lmi_level0(h, discrete, "S")
    E = basis_mats(n)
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
            blocks.append((-c0 - strict_margin(eps, c0) * np.eye(m), Gk))
    Ck = np.zeros((nvar, 2 * n, 2 * n))
    Ck[:nb, :n, :n] = E
    Ck[nb:2 * nb, n:, n:] = E
    C0 = np.zeros((2 * n, 2 * n))
    C0[:n, n:] = kappa * np.eye(n)
    C0[n:, :n] = kappa * np.eye(n)
    blocks.append((C0, Ck))
    tk = np.zeros((nvar, 1, 1))
    diag = np.array([1.0 if i == j else 0.0 for i, j in basis_pairs(n)])
    tk[:nb, 0, 0] = -diag
    tk[nb:2 * nb, 0, 0] = -diag
    if margin_mode:  # trace_bound − tr R̂ − tr Ŝ ≥ 0
        blocks.append((np.full((1, 1), float(trace_bound)), tk))
    else:            # t − tr R̂ − tr Ŝ ≥ 0, minimise t
        tk[-1, 0, 0] = 1.0
        blocks.append((np.zeros((1, 1)), tk))
    res = _solve_either(blocks, _rs_structured(R0, S0, n, blocks, margin_mode), nvar,
                        solver, options, use_cache)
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
        Psi[:i1, :i1] = -sym(Xi)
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
    G0 = -Psi - strict_margin(eps, Psi) * np.eye(m)
    norm_terms = (ipm.Term(0, np.eye(p, p + q), np.eye(q, p + q, p), 1.0),)
    structured = ipm.StructuredSDP(((p, q),), 1, (
        ipm.Block(G0, (ipm.Term(0, P, Q, -1.0),), np.zeros((1, m, m))),
        ipm.Block(np.zeros((p + q, p + q)), norm_terms, np.eye(p + q)[None])))
    res = _solve_either([(G0, G1), (np.zeros((p + q, p + q)), G2)], structured, nvar,
                        solver, options, use_cache)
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
    h = similar_plant(b, G)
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
    res["cond_lyapunov"] = cond_psd(X)
    return res


def _map_back(AK, BK, CK, DK, D22s: np.ndarray, sc: Scaling, dt):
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


# ----------------------------------------------------------------------------------------
# one level of the homotopy
# ----------------------------------------------------------------------------------------
@dataclass
class Level:
    """A controller reached at level ``gamma_target`` (original units).

    ``raw`` is ``(AK, BK, CK, DK)`` for the scaled design plant; ``K`` (the controller of
    the original plant) and ``verification`` (:func:`lmi_gimc.synthesis.verify_controller`)
    are filled in when the level is verified. Route figures: ``R``, ``cond_R`` (df/oe),
    ``sigma``, ``cond_lyapunov``, ``rs_solution`` (rs).
    """

    raw: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    gamma_target: float
    order: int
    gain_bound: float
    status: str
    K: ct.StateSpace | None = None
    verification: dict[str, Any] | None = None
    gamma_verified: float | None = None
    R: np.ndarray | None = None
    cond_R: float | None = None
    sigma: np.ndarray | None = None
    cond_lyapunov: float | None = None
    rs_solution: str | None = None


@dataclass(frozen=True)
class ControllerProblem:
    """The fixed data of the controller stage.

    ``b`` is the design plant with ``z`` scaled by ``z_scale / w_scale`` and ``w`` by
    ``w_scale`` (levels in units of ``z_scale``·γ), ``bd`` the plant the FI steps use (``b``
    or, on the ``"oe"`` route, its dual); ``kw`` / ``fi_kw`` the solver arguments of the
    steps (FI steps may keep the complete sparsity pattern); ``ratio`` and ``climbs`` the
    homotopy's first step ratio and first-failure allowance.
    """

    P: ct.StateSpace
    nmeas: int
    ncon: int
    n: int
    b: PlantBlocks
    bd: PlantBlocks
    D22: np.ndarray
    scaling: Scaling
    route: str
    gamma_opt: float
    gamma_b: float
    z_scale: float
    w_scale: float
    discrete: bool
    kappa: float
    reduced_order_tol: float
    kw: dict[str, Any]
    fi_kw: dict[str, Any]
    ratio: float
    climbs: int


@dataclass
class Walk:
    """What one homotopy walk changes as it goes: the coordinates ``G`` and trust region
    ``rho`` of the next step, whether every level is verified at once (``eager``), the
    levels reached and every solve's result (``stages``: timings, iterations)."""

    G: np.ndarray
    rho: float
    stages: list[dict[str, Any]]
    eager: bool = False
    successes: list[Level] = field(default_factory=list)


def controller_problem(P, nmeas: int, ncon: int, dp: DesignPlant, g: dict[str, Any],
                       gamma_b: float, *, w_split: bool, discrete: bool, kappa: float,
                       reduced_order_tol: float, kw: dict[str, Any],
                       keep_pattern: bool) -> ControllerProblem:
    """The controller stage's data from the design plant and γ_opt's result ``g``.

    ``z`` is scaled by ``1/γ_opt`` (the LMIs then have homogeneous sizes whatever the
    units of z; an infimum at 0 within its accuracy uses ``0.1·σ̄(D11)`` instead); the
    elimination route with γ_opt > 1 and ``w_split`` splits it between z and w
    (``1/√γ_opt`` each). ``keep_pattern``: FI steps of a singular problem keep the
    complete sparsity pattern (docs/lmi.md).
    """
    st, b = dp.structure, dp.b
    gamma_opt = g["gamma"]
    route = "df" if st.S.infinite else ("oe" if st.R.infinite else "rs")
    fi_kw = kw
    if route in ("df", "oe") and (st.R.levels or st.S.levels) and keep_pattern:
        fi_kw = dict(kw, options={**kw["options"], "input_sparse_dropzeros": False})
    g_ref = gamma_opt
    if gamma_opt <= g["accuracy"] or gamma_opt <= 1e-6 * spectral_norm(b.D11):
        g_ref = max(gamma_opt, 0.1 * spectral_norm(b.D11))
    zs = 1.0 / g_ref if g_ref > 0 else 1.0
    # an infimum far below that scale: the homotopy may climb that far from it
    climbs = 6 + (math.ceil(math.log(g_ref / gamma_opt, 4.0)) if 0 < gamma_opt < g_ref
                  else 0)
    sw = 1.0
    if w_split and route == "rs" and zs < 1.0:
        sw = math.sqrt(zs)
        zs = sw
    b = PlantBlocks(b.A, sw * b.B1, b.B2, zs * b.C1, b.C2, zs * sw * b.D11, zs * b.D12,
                    sw * b.D21, b.D22, b.dt)
    return ControllerProblem(
        P=P, nmeas=nmeas, ncon=ncon, n=b.n, b=b,
        bd=transpose_plant(b) if route == "oe" else b, D22=dp.D22, scaling=dp.scaling,
        route=route, gamma_opt=gamma_opt, gamma_b=gamma_b, z_scale=zs * sw, w_scale=sw,
        discrete=discrete, kappa=kappa, reduced_order_tol=reduced_order_tol, kw=kw,
        fi_kw=fi_kw, ratio=0.2 if (st.R.levels or st.S.levels) else 0.1, climbs=climbs)


def level_failure(lvl: Level) -> str | None:
    """Why a verified level misses its target (None: stable, norm ≤ level)."""
    v, gam = lvl.verification, lvl.gamma_target
    if v["stable"] and v["gamma"] <= gam * (1 + 1e-6):
        return None
    return f"verification: stable={v['stable']}, norm/target={v['gamma'] / gam:.8g}"


def verify_level(cp: ControllerProblem, lvl: Level) -> str | None:
    """Verify ``lvl`` on the original plant once (closed loop stable, exact norm ≤ its
    level); None if it holds, else the reason."""
    if lvl.K is None:  # the controller of the original plant, built when needed
        try:
            lvl.K = _map_back(*lvl.raw, cp.D22, cp.scaling, cp.P.dt)
        except SystemError_ as err:
            return f"LinearSystemError: {err}"
    if lvl.verification is None:
        v = verify_controller(cp.P, lvl.K, cp.nmeas, cp.ncon)
        lvl.verification = v
        lvl.gamma_verified = v["gamma"]
    return level_failure(lvl)


def _accept(cp: ControllerProblem, walk: Walk, raw, gam: float,
            **extra) -> tuple[Level | None, str]:
    """The level of controller ``raw`` at ``gam``: an intermediate level is checked for
    closed-loop stability only (its coordinates serve the next step; it is verified in
    full if it has to be delivered), the target (or every level, ``walk.eager``) is
    verified."""
    AK, BK, CK, DK = raw
    if cp.route == "oe":
        AK, BK, CK, DK = AK.T, CK.T, BK.T, DK.T
    lvl = Level(raw=(AK, BK, CK, DK), gamma_target=gam, **extra)
    if gam > cp.gamma_b * (1 + 1e-12) and not walk.eager:
        # the closed-loop eigenvalues of lft(P, K), on the scaled D22 = 0 plant
        b = cp.b
        Acl = np.block([[b.A + b.B2 @ DK @ b.C2, b.B2 @ CK], [BK @ b.C2, AK]])
        lam = np.linalg.eigvals(Acl)
        if not (np.max(np.abs(lam)) < 1 if cp.discrete else np.max(lam.real) < 0):
            return None, "verification: closed loop unstable"
    else:
        why = verify_level(cp, lvl)
        if why:
            return None, why
    walk.successes.append(lvl)
    return lvl, ""


def _fi_level(cp: ControllerProblem, walk: Walk, gam: float,
              gd: float) -> tuple[Level | None, str]:
    """A level by the full-information route, designed at ``gd`` (scaled units)."""
    res = _fi_step(cp.bd, gd, walk.G, walk.rho, cp.discrete, **cp.fi_kw)
    walk.stages.append(res)
    if (res["x"] is None or res["status"] not in SOLVED) and not walk.successes:
        # no level reached yet: the first trust region R̂ ⪰ 1e-6·I can exclude the tiny
        # R of fast modes (a weight pole at 1e4 rad/s)
        res = _fi_step(cp.bd, gd, walk.G, 1e-12, cp.discrete, **cp.fi_kw)
        walk.stages.append(res)
        if res["x"] is not None and res["status"] in SOLVED:
            walk.rho = 1e-12
    if res["x"] is None or res["status"] not in SOLVED:
        return None, f"full-information LMI: {res['status']}"
    lvl, why = _accept(cp, walk, _df_controller(cp.bd, res["F"], res["L"]), gam,
                       R=res["R"], order=cp.n, cond_R=cond_psd(res["R"]),
                       gain_bound=res["tau"] / walk.rho, status=res["status"])
    if lvl is not None:
        walk.G = sqrt_factor(res["R"])
        walk.rho = 1e-2  # trust region: R may shrink 100× per step
    return lvl, why


def _rs_level(cp: ControllerProblem, walk: Walk, gam: float,
              gd: float) -> tuple[Level | None, str]:
    """A level by the elimination route: (R, S) at the midpoint between γ_opt and the
    level (the controller LMI at the level then has the other half as slack), minimum
    trace first, maximum margin at bounded trace if its controller fails."""
    g0 = cp.gamma_opt * cp.z_scale
    gmid = g0 + 0.5 * (gd - g0)
    res = _rs_step(cp.b, gmid, walk.G, cp.kappa, cp.discrete, trace_bound=None, **cp.kw)
    walk.stages.append(res)
    if res["x"] is None or res["status"] not in SOLVED:
        return None, f"(R, S) min-trace LMI: {res['status']}"
    walk.G = res["G"]  # the balancing coordinates of any solution: a better start
    reasons = []
    for attempt in ("min-trace", "max-margin"):
        if attempt == "max-margin":
            # tr R̂ + tr Ŝ = 2 Σσ at the min-trace solution: allow twice that
            res = _rs_step(cp.b, gmid, res["G"], cp.kappa, cp.discrete,
                           trace_bound=4.0 * float(np.sum(res["sigma"])), **cp.kw)
            walk.stages.append(res)
            if res["x"] is None or res["status"] not in SOLVED:
                reasons.append(f"max-margin LMI: {res['status']}")
                break
        try:
            con = _rs_controller(cp.b, res["G"], res["sigma"], gd, cp.discrete,
                                 cp.reduced_order_tol, **cp.kw)
        except SolverError as err:
            reasons.append(f"{attempt}: controller LMI failed ({err.status})")
            continue
        walk.stages.append(con)
        if con["x"] is None or con["status"] not in SOLVED:
            reasons.append(f"{attempt}: controller LMI {con['status']}")
            continue
        lvl, why = _accept(cp, walk, (con["AK"], con["BK"], con["CK"], con["DK"]), gam,
                           order=con["order"], sigma=res["sigma"],
                           cond_lyapunov=con["cond_lyapunov"], gain_bound=con["tau"],
                           status=con["status"], rs_solution=attempt)
        if lvl is not None:
            return lvl, ""
        reasons.append(f"{attempt}: {why}")
    return None, "; ".join(reasons)


def level_step(cp: ControllerProblem, walk: Walk, gam: float) -> tuple[Level | None, str]:
    """A controller at level ``gam`` (original units), or None and the reason.

    Each level is designed inside it by ``_INNER`` of its distance to γ_opt (at least
    1e-4 relative), so that the solver's tolerance and the accuracy of the exact norm
    cannot push the verified norm over it.
    """
    gd = min(gam * (1 - 1e-4), cp.gamma_opt + (1 - _INNER) * (gam - cp.gamma_opt))
    gd *= cp.z_scale
    try:
        if cp.route in ("df", "oe"):
            return _fi_level(cp, walk, gam, gd)
        return _rs_level(cp, walk, gam, gd)
    except (SolverError, np.linalg.LinAlgError, SystemError_) as err:
        return None, f"{type(err).__name__}: {err}"
