"""H2-optimal (LQG) output-feedback synthesis by two Riccati equations, and the H2 norm.

Problem
-------
For the generalized plant ``P`` (inputs ``[w; u]``, outputs ``[z; y]``, blocks as in
:func:`lmi_gimc.partition`) find the stabilising controller ``u = K y`` (positive
feedback, closed loop ``lft(P, K)``) that minimises the H2 norm of ``w → z``.

Continuous time ([ZDG96, Thm 14.7], general ``D12``, ``D21`` through the cross terms)::

    X = care(A, B2, C1ᵀC1, R = D12ᵀD12, S = C1ᵀD12),   F = −R⁻¹(B2ᵀX + D12ᵀC1)
    Y = care(Aᵀ, C2ᵀ, B1B1ᵀ, V = D21D21ᵀ, S = B1D21ᵀ),  L = −(YC2ᵀ + B1D21ᵀ)V⁻¹

and the observer-based controller ``x̂' = A x̂ + B2 u + L (C2 x̂ + D22 u − y)``,
``u = F x̂``, with ``min ‖T_zw‖₂² = tr(B1ᵀXB1) + tr(R F Y Fᵀ)``. A nonzero ``D11`` makes
the H2 norm of every closed loop with a strictly proper controller infinite (the H2
optimal controller ignores it): the design then minimises the norm of the closed loop
without its feedthrough, and :attr:`Design.h2_norm` is ``inf``.

Discrete time (``u_k`` may use ``y_k``: the controller has a feedthrough)::

    X = dare(A, B2, C1ᵀC1, D12ᵀD12, S = C1ᵀD12),   Rx = D12ᵀD12 + B2ᵀXB2
    F = −Rx⁻¹(B2ᵀXA + D12ᵀC1),   F0 = −Rx⁻¹(B2ᵀXB1 + D12ᵀD11)
    Y = dare(Aᵀ, C2ᵀ, B1B1ᵀ, D21D21ᵀ, S = B1D21ᵀ),  Ry = D21D21ᵀ + C2YC2ᵀ
    L = −(AYC2ᵀ + B1D21ᵀ)Ry⁻¹,   DK = F Y C2ᵀ Ry⁻¹ + F0 D21ᵀ Ry⁻¹

with ``u = F x̂ + DK e``, ``e = y − C2 x̂ − D22 u`` and ``x̂⁺ = A x̂ + B2 u − L e``: the
estimates ``x̂_{k|k}``, ``ŵ_{k|k}`` fed to the full-information law ``u = F x + F0 w``.
The optimal value is ``tr(B1ᵀXB1 + D11ᵀD11) − tr(F0ᵀRxF0) + tr(Rx [F F0] Σ [F F0]ᵀ)``
with ``Σ = diag(Y, I) − [YC2ᵀ; D21ᵀ] Ry⁻¹ [C2Y, D21]`` (the error covariance of the
estimates).

Both are the central (``Q = 0``) member of the observer-based Youla parametrisation
with gains ``(F, L)`` (:class:`ObserverGains`); :mod:`lmi_gimc.synthesis.youla` builds
on them.

[ZDG96] K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*, Prentice Hall
1996.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import control as ct
import numpy as np
import scipy.linalg as sla

from ..assumptions import failed_assumptions
from ..errors import AssumptionError, LmiGimcError, SolverError, SystemError_
from ..systems import (
    PlantBlocks,
    as_statespace,
    is_continuous,
    lft,
    partition,
    ss_matrices,
    stability_margin,
    statespace,
)
from .result import Design

__all__ = ["h2syn", "h2_norm", "ObserverGains", "h2_gains", "observer_controller"]


def h2_norm(sys) -> float:
    """Exact H2 norm of a stable system from its observability Gramian.

    Continuous: ``√tr(Bᵀ Wo B)`` with ``Aᵀ Wo + Wo A + Cᵀ C = 0``, ``inf`` if ``D ≠ 0``.
    Discrete: ``√tr(Bᵀ Wo B + Dᵀ D)`` with ``Aᵀ Wo A − Wo + Cᵀ C = 0`` (the impulse
    response sum ``Σ_k tr(g_kᵀ g_k)``, ``g_0 = D``). ``inf`` for an unstable realisation
    (internal stability: every eigenvalue counts). The Gramian is solved on the
    realisation balanced by a diagonal power-of-two similarity (``[[|A|, |B|], [|C|, 0]]``
    balanced), which keeps the trace accurate on stiff closed loops (slow weight poles
    beside fast controller poles).
    """
    S = as_statespace(sys)
    A, B, C, D = ss_matrices(S)
    continuous = is_continuous(S)
    if stability_margin(S) <= 0:
        return math.inf
    if continuous and np.any(D != 0):
        return math.inf
    dd = 0.0 if continuous else float(np.sum(D * D))
    if A.shape[0] == 0:
        return math.sqrt(dd)
    A, B, C = _balanced(A, B, C)
    if continuous:
        W = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    else:
        W = sla.solve_discrete_lyapunov(A.T, C.T @ C)
    val = float(np.trace(B.T @ W @ B)) + dd
    return float(math.sqrt(max(val, 0.0)))


def _balanced(A, B, C):
    """``(T⁻¹AT, T⁻¹B, CT)`` for the diagonal power-of-two ``T`` balancing the bordered
    magnitudes ``[[|A|, |B|], [|C|, 0]]`` (exact in floating point)."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    M = np.zeros((n + m + p, n + m + p))
    M[:n, :n] = np.abs(A)
    M[:n, n:n + m] = np.abs(B)
    M[n + m:, :n] = np.abs(C)
    _, (sc, _) = sla.matrix_balance(M, permute=False, separate=True)
    t = 2.0 ** np.round(np.log2(sc[:n]))
    return A / t[:, None] * t[None, :], B / t[:, None], C * t[None, :]


@dataclass(frozen=True)
class ObserverGains:
    """Gains of an observer-based controller and what the H2 design found.

    Attributes
    ----------
    F : (nu, n)
        State feedback, ``A + B2 F`` stable.
    L : (n, ny)
        Observer gain (predictor form), ``A + L C2`` stable.
    DK : (nu, ny)
        Feedthrough on the innovation ``e = y − C2 x̂ − D22 u`` (zero in continuous time).
    X, Y : (n, n)
        Stabilising Riccati solutions (control, filter).
    h2_value : float
        The optimal H2 norm the Riccati solutions give for the plant they were solved for.
    """

    F: np.ndarray
    L: np.ndarray
    DK: np.ndarray
    X: np.ndarray
    Y: np.ndarray
    h2_value: float


def _care(A, B, Q, R, S):
    """Stabilising solution of ``AᵀX + XA − (XB + S)R⁻¹(BᵀX + Sᵀ) + Q = 0``.

    scipy first; its symmetry test rejects some valid solutions (e.g. ``X = 0`` when
    ``A − BR⁻¹Sᵀ`` is already stable), so on failure the stable invariant subspace of
    the Hamiltonian is taken from an ordered real Schur form and the result checked
    (:func:`_accept`).
    """
    fallback = False
    try:
        X = sla.solve_continuous_are(A, B, Q, R, s=S)
    except (ValueError, np.linalg.LinAlgError):
        fallback = True
        n = A.shape[0]
        RiS = np.linalg.solve(R, S.T)
        Ab = A - B @ RiS
        H = np.block([[Ab, -B @ np.linalg.solve(R, B.T)], [-(Q - S @ RiS), -Ab.T]])
        _, U, k = sla.schur(H, sort="lhp")
        if k != n:
            raise
        X = np.linalg.solve(U[:n, :n].T, U[n:, :n].T).T
    X = 0.5 * (X + X.T)
    K = np.linalg.solve(R, B.T @ X + S.T)
    # one Newton (Kleinman) step: the cost of the policy u = −K x, to rounding level
    Ac = A - B @ K
    Xn = sla.solve_continuous_lyapunov(Ac.T, -(Q + K.T @ R @ K - S @ K - K.T @ S.T))
    if np.all(np.isfinite(Xn)) and np.max(np.linalg.eigvals(Ac).real) < 0:
        X = 0.5 * (Xn + Xn.T)
        K = np.linalg.solve(R, B.T @ X + S.T)
    res = A.T @ X + X @ A - (X @ B + S) @ K + Q
    _accept(res, [A.T @ X, Q, (X @ B + S) @ K], A - B @ K, continuous=True,
            check_residual=fallback)
    return X


def _dare(A, B, Q, R, S):
    """Stabilising solution of ``X = AᵀXA − (AᵀXB + S)(R + BᵀXB)⁻¹(BᵀXA + Sᵀ) + Q``.

    scipy first; on failure the deflated extended symplectic pencil is ordered with QZ
    (scipy's method without its symmetry test) and the result checked (:func:`_accept`).
    """
    fallback = False
    try:
        X = sla.solve_discrete_are(A, B, Q, R, s=S)
    except (ValueError, np.linalg.LinAlgError):
        fallback = True
        X = _dare_qz(A, B, Q, R, S)
    X = 0.5 * (X + X.T)
    K = np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A + S.T)
    Ac = A - B @ K  # one Newton (Hewer) step, as for the CARE
    Xn = sla.solve_discrete_lyapunov(Ac.T, Q + K.T @ R @ K - S @ K - K.T @ S.T)
    if np.all(np.isfinite(Xn)) and np.max(np.abs(np.linalg.eigvals(Ac))) < 1:
        X = 0.5 * (Xn + Xn.T)
        K = np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A + S.T)
    res = A.T @ X @ A - X - (A.T @ X @ B + S) @ K + Q
    _accept(res, [X, Q, A.T @ X @ A, (A.T @ X @ B + S) @ K], A - B @ K, continuous=False,
            check_residual=fallback)
    return X


def _dare_qz(A, B, Q, R, S):
    n, m = B.shape
    H = np.block([[A, np.zeros((n, n)), B], [-Q, np.eye(n), -S], [S.T, np.zeros((m, n)), R]])
    J = np.block([[np.eye(n), np.zeros((n, n + m))],
                  [np.zeros((n, n)), A.T, np.zeros((n, m))],
                  [np.zeros((m, n)), -B.T, np.zeros((m, m))]])
    q, _ = np.linalg.qr(H[:, -m:], mode="complete")
    H2 = q[:, m:].T @ H[:, :2 * n]
    J2 = q[:, m:].T @ J[:, :2 * n]
    *_, U = sla.ordqz(H2, J2, sort="iuc", output="real")
    return np.linalg.solve(U[:n, :n].T, U[n:, :n].T).T


def _accept(residual, terms, closed, *, continuous: bool, check_residual: bool) -> None:
    """Raise LinAlgError unless the closed-loop matrix is stable and (if asked, for the
    fallback solutions) the Riccati residual is within 1e-6 of the largest term."""
    scale = max(max(float(np.abs(t).max()) for t in terms), 1e-300)
    if not np.all(np.isfinite(residual)) or (
            check_residual and float(np.abs(residual).max()) > 1e-6 * scale):
        raise np.linalg.LinAlgError("Riccati residual too large")
    eig = np.linalg.eigvals(closed)
    if (np.max(eig.real) >= 0) if continuous else (np.max(np.abs(eig)) >= 1):
        raise np.linalg.LinAlgError("the Riccati solution is not stabilising")


def _gains_continuous(b: PlantBlocks) -> ObserverGains:
    R = b.D12.T @ b.D12
    V = b.D21 @ b.D21.T
    X = _care(b.A, b.B2, b.C1.T @ b.C1, R, b.C1.T @ b.D12)
    Y = _care(b.A.T, b.C2.T, b.B1 @ b.B1.T, V, b.B1 @ b.D21.T)
    F = -np.linalg.solve(R, b.B2.T @ X + b.D12.T @ b.C1)
    L = -np.linalg.solve(V, b.C2 @ Y + b.D21 @ b.B1.T).T
    val = np.trace(b.B1.T @ X @ b.B1) + np.trace(R @ F @ Y @ F.T)
    return ObserverGains(F, L, np.zeros((b.nu, b.ny)), X, Y, math.sqrt(max(val, 0.0)))


def _gains_discrete(b: PlantBlocks) -> ObserverGains:
    A, B1, B2, C1, C2 = b.A, b.B1, b.B2, b.C1, b.C2
    D11, D12, D21 = b.D11, b.D12, b.D21
    X = _dare(A, B2, C1.T @ C1, D12.T @ D12, C1.T @ D12)
    Y = _dare(A.T, C2.T, B1 @ B1.T, D21 @ D21.T, B1 @ D21.T)
    Rx = D12.T @ D12 + B2.T @ X @ B2
    Ry = D21 @ D21.T + C2 @ Y @ C2.T
    F = -np.linalg.solve(Rx, B2.T @ X @ A + D12.T @ C1)
    F0 = -np.linalg.solve(Rx, B2.T @ X @ B1 + D12.T @ D11)
    L = -np.linalg.solve(Ry, C2 @ Y @ A.T + D21 @ B1.T).T
    G = np.vstack([Y @ C2.T, D21.T])                       # cov([x; w], innovation)
    Mx = np.linalg.solve(Ry, G.T).T                        # [Mx_x; Mx_w]
    DK = np.hstack([F, F0]) @ Mx
    Sigma = sla.block_diag(Y, np.eye(b.nw)) - Mx @ G.T
    FF = np.hstack([F, F0])
    val = (np.trace(B1.T @ X @ B1 + D11.T @ D11) - np.trace(F0.T @ Rx @ F0)
           + np.trace(Rx @ FF @ Sigma @ FF.T))
    return ObserverGains(F, L, DK, X, Y, math.sqrt(max(float(val), 0.0)))


def h2_gains(b: PlantBlocks) -> ObserverGains:
    """H2-optimal gains of the partitioned plant ``b`` (module docstring).

    Raises
    ------
    SolverError
        A Riccati equation has no stabilising solution (the caller checks the
        assumptions first; this reports what scipy found).
    """
    if b.n == 0:
        z = np.zeros((0, 0))
        return ObserverGains(np.zeros((b.nu, 0)), np.zeros((0, b.ny)),
                             np.zeros((b.nu, b.ny)), z, z, 0.0)
    try:
        with np.errstate(all="ignore"):
            g = _gains_discrete(b) if b.dt else _gains_continuous(b)
    except (ValueError, np.linalg.LinAlgError) as err:
        raise SolverError(f"H2 Riccati equation not solved: {err}",
                          hint="check stabilisability/detectability and the rank of "
                               "D12, D21") from err
    if not (np.all(np.isfinite(g.F)) and np.all(np.isfinite(g.L))):
        raise SolverError("H2 Riccati solution is not finite")
    return g


def observer_controller(b: PlantBlocks, F, L, DK=None) -> ct.StateSpace:
    """Observer-based controller ``u = F x̂ + DK e`` (``u = K y``, positive feedback).

    ``x̂⁺ = A x̂ + B2 u − L e``, ``e = y − C2 x̂ − D22 u`` (``x̂'`` in continuous time).
    ``DK`` defaults to zero. Raises :class:`SystemError_` if ``I + DK D22`` is singular.
    """
    DK = np.zeros((b.nu, b.ny)) if DK is None else np.asarray(DK, dtype=float)
    # u = F x̂ + DK (y − C2 x̂ − D22 u)  =>  u = E (F − DK C2) x̂ + E DK y
    M = np.eye(b.nu) + DK @ b.D22
    if np.linalg.cond(M) > 1e12:
        raise SystemError_("ill-posed observer-based controller: I + DK D22 is singular")
    CK = np.linalg.solve(M, F - DK @ b.C2)
    DKy = np.linalg.solve(M, DK)
    # e = y − C2 x̂ − D22 u = (I − D22 DKy) y − (C2 + D22 CK) x̂
    Ce = -(b.C2 + b.D22 @ CK)
    De = np.eye(b.ny) - b.D22 @ DKy
    AK = b.A + b.B2 @ CK - L @ Ce
    BK = b.B2 @ DKy - L @ De
    return statespace(AK, BK, CK, DKy, b.dt)


def _check(P, nmeas: int, ncon: int, method: str):
    if method not in ("riccati",):
        raise LmiGimcError(f"unknown H2 method {method!r}; choose 'riccati'")
    failed = failed_assumptions(P, nmeas, ncon, needed_by="riccati")
    if failed:
        raise AssumptionError(
            "the H2 Riccati synthesis needs: " + "; ".join(str(a) for a in failed),
            failed)


def h2syn(P, nmeas: int, ncon: int, method: str = "riccati") -> Design:
    """H2-optimal controller of the generalized plant ``P``, verified.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``; continuous or discrete.
    nmeas, ncon : int
        Number of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    method : {"riccati"}
        Two Riccati equations (module docstring).

    Returns
    -------
    Design
        ``method = "h2"``, ``objective = "h2"``; ``h2_norm`` the exact H2 norm of
        ``lft(P, K)`` by Gramians (:func:`h2_norm`; ``inf`` for a continuous plant with
        ``D11 ≠ 0``), ``h2_opt`` the Riccati value; ``info["h2_norm_strictly_proper"]``
        the exact norm of the closed loop without its feedthrough. ``gamma`` is the exact
        H∞ norm of the same closed loop, ``gamma_opt`` NaN (no H∞ claim).
        ``certificate``: ``X``, ``Y``, ``F``, ``L``, ``DK``.

    Raises
    ------
    AssumptionError
        A Riccati assumption fails (stabilisability, detectability, rank of ``D12`` or
        ``D21``, zeros of ``P12``/``P21`` on the stability boundary); the message names it.
    SolverError
        A Riccati equation has no stabilising solution numerically.
    """
    Ps = as_statespace(P, name="P")
    b = partition(Ps, nmeas, ncon)
    _check(Ps, nmeas, ncon, method)
    t0 = time.perf_counter()
    g = h2_gains(b)
    K = observer_controller(b, g.F, g.L, g.DK)
    solve_time = time.perf_counter() - t0
    CL = lft(Ps, K, nmeas, ncon)
    Dcl = np.asarray(CL.D, dtype=float)
    strictly = statespace(CL.A, CL.B, CL.C, np.zeros_like(Dcl) if not b.dt else Dcl, b.dt)
    info = {"status": "optimal", "solver": "scipy Riccati", "solve_time": solve_time,
            "compile_time": 0.0, "h2_norm_strictly_proper": h2_norm(strictly),
            "d11_nonzero": bool(not b.dt and np.any(Dcl != 0))}
    d = Design.from_controller("h2", Ps, nmeas, ncon, K, gamma_opt=math.nan,
                               gamma_opt_accuracy=None, gamma_target=math.inf, info=info,
                               certificate={"X": g.X, "Y": g.Y, "F": g.F, "L": g.L,
                                            "DK": g.DK})
    d.objective = "h2"
    d.h2_opt = g.h2_value
    d.h2_norm = h2_norm(d.closed_loop)
    return d
