"""Stabilising solutions of the algebraic Riccati equations of H∞ synthesis.

:func:`solve_care` solves ``AᵀX + XA + XRX + Q = 0`` for the symmetric ``X`` that makes
``A + RX`` stable, with ``R`` and ``Q`` symmetric and possibly indefinite (the H∞ case),
from the stable invariant subspace of the Hamiltonian ``H = [[A, R], [−Q, −Aᵀ]]``.

Deflation
---------
Weights and plants put modes into ``A`` that the equation cannot see: a stable mode in
the kernel of ``Q`` that ``A`` keeps there (an unobservable mode of ``(Q, A)``) is an
eigenvalue of ``H`` with eigenvector ``[v; 0]``, so ``X v = 0``. Such modes — the slow
pole ``−ωB·A`` of a textbook performance weight seen by the filter equation, or every
stable mode when no noise escapes the measurement — put eigenvalue pairs of ``H``
arbitrarily close to the imaginary axis, where an ordered Schur form cannot separate
them and ``X`` comes out wrong. :func:`solve_care` removes them first: in orthonormal
coordinates ``[V_r, V_s]`` with ``V_s`` the stable part of the unobservable subspace,
``X = V_r X_r V_rᵀ`` where ``X_r`` solves the reduced equation on ``V_r`` (exact: the
cross terms vanish because ``V_s`` is ``A``-invariant and in the kernel of ``Q``).

Decisions (stated tolerances)
-----------------------------
* ``Q`` has kernel direction ``v`` when its eigenvalue is below ``RANK_RTOL`` times
  ``q_scale`` (the size ``Q`` would have without cancellation, given by the caller); a
  direction leaves the unobservable subspace when ``‖(I − VVᵀ) A v‖ > RANK_RTOL·‖A‖``.
* An eigenvalue of the reduced ``H`` is on the imaginary axis when
  ``|Re λ| ≤ AXIS_RTOL·|λ| + AXIS_ATOL·‖H‖``: the first term is the relative accuracy of
  a well-conditioned eigenvalue, the second the rounding floor of the Schur form.
* ``X`` is at infinity when ``cond(X₁) > X1_COND_MAX`` for the orthonormal stable basis
  ``[X₁; X₂]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

__all__ = ["CareSolution", "Deflation", "solve_care", "care_residual", "deflation_basis",
           "deflation_holds", "symplectic_scaling", "unobservable_subspace", "AXIS_RTOL",
           "AXIS_ATOL", "X1_COND_MAX", "RANK_RTOL"]

AXIS_RTOL = 1e-8
AXIS_ATOL = 1e-13
X1_COND_MAX = 1e15
RANK_RTOL = 1e-11
_EPS = float(np.finfo(float).eps)
_TINY = float(np.finfo(float).tiny)


@dataclass(frozen=True)
class Deflation:
    """Orthogonal ``T = [V_r, V_s]`` with ``V_s`` (``k`` columns) the stable
    unobservable subspace of ``(Q, A)``, reusable while :func:`deflation_holds`, and the
    symplectic scaling ``d`` of the reduced equation (None until chosen).

    Keeping ``d`` fixed along a γ search keeps the margins continuous in γ.
    """

    T: np.ndarray
    k: int
    d: np.ndarray | None = None


@dataclass(frozen=True)
class CareSolution:
    """Outcome of :func:`solve_care`.

    ``X`` is None when no stabilising solution exists (numerically); ``reason`` says
    why. ``margin`` estimates ``1/λ`` for the eigenvalue of the (scaled) solution that is
    largest in magnitude: positive while the solution is positive semidefinite, through
    zero when it escapes to infinity, negative beyond (``nan`` when the stable subspace
    does not have full dimension; ``inf`` when nothing is left after deflation).
    ``axis_margin`` is signed likewise for eigenvalues meeting on the imaginary axis:
    ``(min |Re λ|/‖H‖₁)²`` while none is on it, ``−(δ/‖H‖₁)²`` with ``2δ`` the smallest
    gap between the eigenvalues on it (both tend to zero linearly at the meeting point;
    ``nan`` when not computed).
    ``sigma_min`` is the smallest singular value of ``X₁`` (1 when nothing is solved),
    ``axis_distance`` the smallest ``|Re λ|/‖H‖₁`` over the reduced Hamiltonian's
    eigenvalues (``inf`` when none), ``cond_x1`` the condition number of ``X₁``,
    ``deflation`` the basis used (its ``k`` stable modes removed).
    ``subspace_error`` bounds the rounding error of the orthonormal stable basis
    ``[X₁; X₂]`` (LAPACK's ``ε‖H‖_F / sep`` with ``sep`` from dtrsen; ``nan`` when not
    computed): ``sigma_min`` below it cannot tell a singular ``X₁`` from a regular one.
    """

    X: np.ndarray | None
    reason: str
    sigma_min: float
    axis_distance: float
    cond_x1: float
    deflation: Deflation
    margin: float = math.nan
    axis_margin: float = math.nan
    subspace_error: float = math.nan

    @property
    def deflated(self) -> int:
        return self.deflation.k


def _null_space(M: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of the right null space of M (singular values ≤ tol)."""
    if M.shape[0] == 0:
        return np.eye(M.shape[1])
    _, s, vt = np.linalg.svd(M, full_matrices=True)
    rank = int(np.sum(s > tol))
    return vt[rank:].T


def _a_tol(A: np.ndarray) -> float:
    return RANK_RTOL * max(float(np.abs(A).sum(axis=0).max()) if A.size else 0.0,
                           np.finfo(float).tiny)


def unobservable_subspace(A: np.ndarray, Q: np.ndarray, q_scale: float) -> np.ndarray:
    """Orthonormal basis of the largest ``A``-invariant subspace inside ``ker Q``."""
    n = A.shape[0]
    q, U = np.linalg.eigh(0.5 * (Q + Q.T))
    V = U[:, np.abs(q) <= RANK_RTOL * q_scale]
    a_tol = _a_tol(A)
    while V.shape[1] > 0:
        AV = A @ V
        c = _null_space(AV - V @ (V.T @ AV), a_tol)
        if c.shape[1] == V.shape[1]:
            return V
        V = V @ c
        if V.shape[1]:
            V = np.linalg.qr(V)[0]
    return np.zeros((n, 0))


def deflation_basis(A: np.ndarray, Q: np.ndarray, q_scale: float) -> Deflation:
    """:class:`Deflation` of ``(A, Q)``: the stable part of the unobservable subspace last."""
    n = A.shape[0]
    V = unobservable_subspace(A, Q, q_scale)
    if V.shape[1] == 0:
        return Deflation(np.eye(n), 0)
    T, Z, k = _ordered_schur(V.T @ A @ V)[:3]
    if k == 0:
        return Deflation(np.eye(n), 0)
    full = np.linalg.qr(V @ Z[:, :k], mode="complete")[0]
    return Deflation(np.hstack([full[:, k:], full[:, :k]]), k)


def deflation_holds(d: Deflation, A: np.ndarray, Q: np.ndarray, q_scale: float) -> bool:
    """Is ``V_s`` of ``d`` still in ``ker Q``, ``A``-invariant and stable?"""
    if d.k == 0 or d.T.shape[0] != A.shape[0]:
        return d.k == 0 and d.T.shape[0] == A.shape[0]
    r = A.shape[0] - d.k
    Vr, Vs = d.T[:, :r], d.T[:, r:]
    AVs = A @ Vs
    if np.abs(Vr.T @ AVs).max(initial=0.0) > _a_tol(A):
        return False
    if np.abs(Q @ Vs).max(initial=0.0) > RANK_RTOL * q_scale:
        return False
    return bool(np.all(np.linalg.eigvals(Vs.T @ AVs).real < 0))


def _ordered_schur(H: np.ndarray):
    """Real Schur form with the open-left-half-plane eigenvalues first (LAPACK dgees):
    ``(T, Z, sdim, eigenvalues)``."""
    T, sdim, wr, wi, Z, _, info = lapack.dgees(lambda re, im: re < 0, H, compute_v=1,
                                               sort_t=1)
    if info < 0:
        raise np.linalg.LinAlgError(f"dgees: illegal argument {-info}")
    return T, Z, sdim, wr + 1j * wi


def symplectic_scaling(A: np.ndarray, R: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Powers of two ``d`` balancing the Hamiltonian by the symplectic ``diag(D, D⁻¹)``.

    :func:`scipy.linalg.matrix_balance` of ``|H|`` gives scalings ``[s₁; s₂]``; the
    symplectic similarity nearest to it has ``D = √(s₁/s₂)``. In the scaled coordinates
    ``X̃ = D X D`` solves the equation with ``D⁻¹AD``, ``D⁻¹RD⁻¹`` and ``DQD``: a solution
    whose entries span many decades (a fast weight mode with a large output gain)
    becomes well scaled, and so does its stable basis.
    """
    n = A.shape[0]
    H = np.block([[np.abs(A), np.abs(R)], [np.abs(Q), np.abs(A.T)]])
    _, (sc, _) = sla.matrix_balance(H, permute=False, separate=True)
    return 2.0 ** np.round(0.5 * np.log2(sc[:n] / sc[n:]))


def solve_care(A: np.ndarray, R: np.ndarray, Q: np.ndarray, *, q_scale: float,
               require_psd: bool = True, deflation: Deflation | None = None
               ) -> CareSolution:
    """Stabilising solution of ``AᵀX + XA + XRX + Q = 0`` (module docstring).

    Parameters
    ----------
    A, R, Q : (n, n) arrays; R and Q symmetric.
    q_scale : float
        The size of the terms whose cancellation forms ``Q`` (e.g. ``‖C₁‖²``): the
        reference of its rank decisions.
    require_psd : bool
        Reject a stabilising solution that is not positive semidefinite.
    deflation : Deflation, optional
        The basis (and scaling) of an earlier call on nearby data, reused when the basis
        still holds; the result carries the one used.
    """
    n = A.shape[0]
    if deflation is None or not deflation_holds(deflation, A, Q, q_scale):
        deflation = deflation_basis(A, Q, q_scale)
    r = n - deflation.k
    if r == 0:
        return CareSolution(np.zeros((n, n)), "", 1.0, math.inf, 1.0, deflation, math.inf)
    if deflation.k:
        Vr = deflation.T[:, :r]
        Ar, Rr, Qr = Vr.T @ A @ Vr, Vr.T @ R @ Vr, Vr.T @ Q @ Vr
    else:
        Vr, Ar, Rr, Qr = None, A, R, Q
    d = deflation.d
    if d is None:
        d = symplectic_scaling(Ar, Rr, Qr)
        deflation = Deflation(deflation.T, deflation.k, d)
    dd = np.outer(d, d)
    sol = _reduced(Ar * d[None, :] / d[:, None], Rr / dd, Qr * dd, deflation, require_psd)
    if sol.X is None:
        return sol
    X = sol.X / dd
    if Vr is not None:
        X = Vr @ X @ Vr.T
    return CareSolution(X, "", sol.sigma_min, sol.axis_distance, sol.cond_x1, deflation,
                        sol.margin, sol.axis_margin, sol.subspace_error)


def _axis_margin(lam: np.ndarray, re: np.ndarray, on_axis: np.ndarray,
                 h_norm: float) -> float:
    """Signed distance of the spectrum ``lam`` (``re = |Re λ|``) from a meeting on the
    imaginary axis (see :class:`CareSolution`)."""
    scale = max(h_norm, _TINY)
    if not on_axis.any():
        return (float(re.min()) / scale) ** 2
    w = np.sort(lam[on_axis].imag)
    gap = float(np.min(np.diff(w))) if w.size > 1 else 0.0
    return -((0.5 * gap / scale) ** 2)


def _subspace_error(T: np.ndarray, Z: np.ndarray, k: int) -> float:
    """``ε‖T‖_F / sep(T₁₁, T₂₂)`` for the leading ``k``-dimensional invariant subspace of
    the ordered Schur form ``T`` (LAPACK Users' Guide, §4.8: its error bound)."""
    n = T.shape[0]
    select = np.zeros(n, dtype=np.int32)
    select[:k] = 1
    m = k * (n - k)
    *_, sep, info = lapack.dtrsen(select, T, Z, job="V", lwork=max(1, n, 2 * m),
                                  liwork=max(1, m))
    if info != 0 or not sep > 0:
        return math.inf
    return float(_EPS * np.linalg.norm(T) / sep)


def _hamiltonian_matrix(A: np.ndarray, R: np.ndarray, Q: np.ndarray) -> np.ndarray:
    r = A.shape[0]
    H = np.empty((2 * r, 2 * r))
    H[:r, :r], H[:r, r:], H[r:, :r], H[r:, r:] = A, R, -Q, -A.T
    return H


def _reduced(A: np.ndarray, R: np.ndarray, Q: np.ndarray, deflation: Deflation,
             require_psd: bool) -> CareSolution:
    """The ordered-Schur solution of the deflated, scaled equation."""
    r = A.shape[0]
    H = _hamiltonian_matrix(A, R, Q)
    if not np.isfinite(H).all():
        return CareSolution(None, "Hamiltonian has non-finite entries", 0.0, 0.0, math.inf,
                            deflation)
    T, Z, sdim, lam = _ordered_schur(H)
    h_norm = float(np.abs(H).sum(axis=0).max())
    re = np.abs(lam.real)
    axis = float(re.min()) / max(h_norm, _TINY)
    on_axis = re <= AXIS_RTOL * np.abs(lam) + AXIS_ATOL * h_norm
    am = _axis_margin(lam, re, on_axis, h_norm)
    if on_axis.any():
        return CareSolution(None, "Hamiltonian has eigenvalues on the imaginary axis",
                            0.0, axis, math.inf, deflation, axis_margin=am)
    if sdim != r:
        return CareSolution(None, f"stable invariant subspace has dimension {sdim}, not {r}",
                            0.0, axis, math.inf, deflation, axis_margin=am)
    X1, X2 = Z[:r, :r], Z[r:, :r]
    sub = _subspace_error(T, Z, r)
    s = np.linalg.svd(X1, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else math.inf
    if not cond <= X1_COND_MAX:
        U, _, Vt = np.linalg.svd(X1)
        c = float(U[:, -1] @ X2 @ Vt[-1])  # X u = (c/σ) u along the smallest σ of X1
        margin = min(float(s[-1] / c) if c != 0 else 0.0, 0.0)
        return CareSolution(None, "X1 is (numerically) singular: the solution is at infinity",
                            float(s[-1]), axis, cond, deflation, margin, am, sub)
    X = np.linalg.solve(X1.T, X2.T).T
    X = 0.5 * (X + X.T)
    ev = np.linalg.eigvalsh(X)
    big = ev[0] if abs(ev[0]) > abs(ev[-1]) else ev[-1]
    margin = float(1.0 / big) if big != 0 else math.inf
    if require_psd:
        a1 = float(np.abs(A).sum(axis=0).max())
        x_scale = float(np.abs(Q).sum(axis=0).max()) / max(a1, 1e-300)
        x_scale = max(x_scale, float(np.abs(X).max()))
        tol = 1e-8 * max(abs(float(ev[0])), abs(float(ev[-1]))) + 100.0 * _EPS * cond * x_scale
        if ev[0] < -tol:
            return CareSolution(None, f"solution is not positive semidefinite "
                                f"(λ_min = {ev[0]:.3g})", float(s[-1]), axis, cond,
                                deflation, min(margin, -abs(margin)), am, sub)
    return CareSolution(X, "", float(s[-1]), axis, cond, deflation, margin, am, sub)


def care_residual(A, R, Q, X, q_scale: float = 0.0) -> float:
    """``‖AᵀX + XA + XRX + Q‖ / (2‖A‖‖X‖ + ‖R‖‖X‖² + max(‖Q‖, q_scale))`` (Frobenius);
    ``q_scale`` as in :func:`solve_care` (a ``Q`` that cancels to rounding is measured
    against the terms it cancelled from)."""
    nrm = np.linalg.norm
    res = A.T @ X + X @ A + X @ R @ X + Q
    scale = 2 * nrm(A) * nrm(X) + nrm(R) * nrm(X) ** 2 + max(nrm(Q), q_scale)
    return float(nrm(res) / scale) if scale > 0 else 0.0
