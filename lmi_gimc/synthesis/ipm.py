"""A primal-dual interior-point method for LMIs with congruence structure.

The bounded-real LMIs of the LMI method are linear in matrix variables through terms
``c (Kᵀ X N + Nᵀ Xᵀ K)``. This module solves

    minimise qᵀx  subject to  G_b(x) = G_b0 + Σ_t c_t (K_tᵀ X_g(t) N_t + N_tᵀ X_g(t)ᵀ K_t)
                                       + Σ_s x_s D_bs ⪰ 0     for every block b,

where ``x`` stacks the coordinates of the matrix variables (symmetric ``X = Σ x_k E_k``
over the basis of :func:`~lmi_gimc.synthesis.lmi.algebra.basis_mats`, or general
``X = x.reshape(p, q)``) and then the scalar variables. The Newton system of each
iteration is the Schur complement ``M_kl = Σ_b tr(A_bk Z_b⁻¹ A_bl Y_b)`` (HKM direction,
Mehrotra predictor-corrector, infeasible start). Its entries between two terms are
products of ``r × r`` matrices gathered by index (``_term_pair``): forming ``M`` costs
``O(r⁴)`` per block instead of the ``O(nvar² m²)`` of dense coefficient matrices, and the
Cholesky factor of ``M`` (``O(nvar³)``, BLAS) dominates. ``docs/lmi.md`` ("Structured
interior point") records the measurements against Clarabel.

:func:`solve` returns the conic layer's result dict (``status`` in cvxpy's names, ``x``,
``duals`` = ``Y_b``, times, ``report``); :func:`dense_data` expands a problem into the
conic layer's ``(G0, Gk)`` blocks, which any other solver of the layer takes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..errors import OptionError, SolverError

__all__ = ["Term", "Block", "StructuredSDP", "solve", "dense_data", "OPTIONS"]

OPTIONS: dict[str, Any] = {"max_iter": 100, "tol_gap_rel": 1e-9, "tol_gap_abs": 1e-10,
                           "tol_feas": 1e-9, "step": 0.98, "primal_only": False,
                           "trajectory": False}
"""Default options: iteration limit, stopping tolerances (relative gap, absolute gap,
relative residuals), the fraction of the way to the cone boundary of each step,
``primal_only``: a solve that does not converge ends "optimal_inaccurate" at any primal
feasible iterate (for callers that use ``x`` only and check it themselves), and
``trajectory``: the result also holds the iterates' ``x`` whose primal residual is at most
1e-7 of the data's size, in order (``"trajectory"``; interior points of the blocks up to
that residual, for callers that certify them themselves)."""


@dataclass(frozen=True)
class Term:
    """``c (Kᵀ X N + Nᵀ Xᵀ K)`` with ``X`` the matrix variable ``group``; ``K (p, m)``,
    ``N (q, m)`` (``p = q = r`` for a symmetric variable)."""

    group: int
    K: np.ndarray
    N: np.ndarray
    c: float = 1.0


@dataclass(frozen=True)
class Block:
    """One LMI ``G0 + Σ terms + Σ_s x_s scalars[s] ⪰ 0``; ``scalars`` is ``(nscalar, m, m)``
    (zeros where a scalar does not enter). A small block may instead give every
    variable's coefficient densely: ``dense`` of shape ``(nvar, m, m)``, no terms and no
    scalars then."""

    G0: np.ndarray
    terms: tuple[Term, ...]
    scalars: np.ndarray
    dense: np.ndarray | None = None


@dataclass(frozen=True)
class StructuredSDP:
    """Matrix variables ``shapes`` (``(r,)`` symmetric r × r, ``(p, q)`` general), then
    ``nscalar`` scalars; the blocks."""

    shapes: tuple[tuple[int, ...], ...]
    nscalar: int
    blocks: tuple[Block, ...]
    _index: list = field(default_factory=list, compare=False, repr=False)

    @cached_property
    def sizes(self) -> list[int]:
        return [_size(s) for s in self.shapes]

    @cached_property
    def nvar(self) -> int:
        return sum(self.sizes) + self.nscalar

    def offsets(self) -> list[int]:
        return self._offsets

    @cached_property
    def _offsets(self) -> list[int]:
        return list(np.concatenate([[0], np.cumsum(self.sizes)]).astype(int))


def _size(shape: tuple[int, ...]) -> int:
    return shape[0] * (shape[0] + 1) // 2 if len(shape) == 1 else shape[0] * shape[1]


@lru_cache(maxsize=64)
def _pairs(shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row and column of each coordinate, and its weight in the swap sum (½ on the
    diagonal of a symmetric variable, where both orders are the same basis matrix)."""
    if len(shape) == 1:
        a, b = np.triu_indices(shape[0])
        return a, b, np.where(a == b, 0.5, 1.0)
    a, b = np.divmod(np.arange(shape[0] * shape[1]), shape[1])
    return a, b, np.ones(a.size)


def _matrix(shape: tuple[int, ...], x: np.ndarray) -> np.ndarray:
    if len(shape) == 2:
        return x.reshape(shape)
    ab, ba, _ = _layout(shape)  # together every entry
    X = np.empty(shape[0] * shape[0])
    X[ab] = x
    X[ba] = x
    return X.reshape(shape[0], shape[0])


def _coords(shape: tuple[int, ...], F: np.ndarray) -> np.ndarray:
    """Coordinates of the linear functional ``E ↦ tr(G(E) V)`` given ``F`` with
    ``tr(G(e_a e_bᵀ) V) = F_ab``."""
    if len(shape) == 2:
        return F.ravel()
    ab, ba, w = _layout(shape)  # (F_ab + F_ba)·½ on the diagonal is F_aa exactly
    return (np.take(F, ab) + np.take(F, ba)) * w


def _apply(sdp: StructuredSDP, x: np.ndarray) -> list[np.ndarray]:
    off = sdp.offsets()
    X = [_matrix(s, x[off[g]:off[g + 1]]) for g, s in enumerate(sdp.shapes)]
    xs = x[off[-1]:]
    out = []
    for blk in sdp.blocks:
        if blk.dense is not None:
            out.append(np.einsum("k,kij->ij", x, blk.dense))
            continue
        G = np.einsum("s,sij->ij", xs, blk.scalars) if sdp.nscalar else np.zeros_like(blk.G0)
        for t in blk.terms:
            T = t.c * (t.K.T @ X[t.group] @ t.N)
            G = G + T + T.T
        out.append(G)
    return out


def _adjoint(sdp: StructuredSDP, V: list[np.ndarray]) -> np.ndarray:
    """``𝒜*(V)``: the coordinates of ``x ↦ Σ_b tr(𝒜_b(x) V_b)``."""
    off = sdp.offsets()
    out = np.zeros(sdp.nvar)
    for blk, v in zip(sdp.blocks, V, strict=True):
        if blk.dense is not None:
            out += np.einsum("kij,ij->k", blk.dense, v)
            continue
        for t in blk.terms:
            out[off[t.group]:off[t.group + 1]] += _coords(
                sdp.shapes[t.group], 2 * t.c * (t.K @ v @ t.N.T))
        if sdp.nscalar:
            out[off[-1]:] += np.einsum("sij,ij->s", blk.scalars, v)
    return out


def dense_data(sdp: StructuredSDP) -> list[tuple[np.ndarray, np.ndarray]]:
    """The blocks as the conic layer's ``(G0, Gk (nvar, m, m))``."""
    nvar = sdp.nvar
    out = []
    for blk in sdp.blocks:
        one = StructuredSDP(sdp.shapes, sdp.nscalar, (blk,))
        Gk = np.stack([_apply(one, e)[0] for e in np.eye(nvar)]) if nvar else \
            np.zeros((0,) + blk.G0.shape)
        out.append((blk.G0, Gk))
    return out


def _term_pair(t: Term, u: Term, A: np.ndarray, B: np.ndarray, rows, cols,
               out: np.ndarray) -> None:
    """Add ``tr(G_t(E_k) A G_u(E_l) B)`` to ``out[k, l]`` for the coordinates k of t's
    variable (``rows``) and l of u's (``cols``); ``rows``/``cols`` are :func:`_layout`
    tuples.

    With ``k_a = Kᵀe_a`` and ``n_b = Nᵀe_b``, ``G_t(e_a e_bᵀ) = c (k_a n_bᵀ + n_b k_aᵀ)``,
    so each entry for general basis matrices is a sum of four products of entries of
    ``N A K'ᵀ``, ``N A N'ᵀ``, ``K A K'ᵀ``, ``K A N'ᵀ`` with ``N' B Kᵀ``, ``K' B Kᵀ``,
    ``N' B Nᵀ``, ``K' B Nᵀ`` (primes: u's factors). For two symmetric variables
    :func:`_symmetric_pair` gives the block; otherwise the tensor is built by
    broadcasting, and a symmetric variable's coordinates add the swapped index pairs
    (:func:`_gather`).
    """
    KA, NA = t.K @ A, t.N @ A
    BK, BN = B @ u.K.T, B @ u.N.T
    if rows[1] is not None and cols[1] is not None:
        _symmetric_pair(t, u, KA, NA, BK, BN, out)
        return
    Q1, Q2 = (t.K @ BN).T, (t.K @ BK).T        # N' B Kᵀ, K' B Kᵀ
    Q3, Q4 = (t.N @ BN).T, (t.N @ BK).T        # N' B Nᵀ, K' B Nᵀ
    F = (Q1.T[:, None, None, :] * (NA @ u.K.T)[None, :, :, None]
         + Q2.T[:, None, :, None] * (NA @ u.N.T)[None, :, None, :]
         + (KA @ u.K.T)[:, None, :, None] * Q3.T[None, :, None, :]
         + (KA @ u.N.T)[:, None, None, :] * Q4.T[None, :, :, None])
    F = F.reshape(F.shape[0] * F.shape[1], F.shape[2] * F.shape[3])
    out += (t.c * u.c) * _gather(F, rows, cols)


def _symmetric_pair(t: Term, u: Term, KA, NA, BK, BN, out: np.ndarray) -> None:
    """Add the block of :func:`_term_pair` for two symmetric variables (the terms'
    factors ``t.c·u.c`` included) to ``out``. Relabelling the swapped indices turns each
    of the four products into ``P_i[b, c]·Q_i[a, d]``, so with ``U = Σ_i vec(Q_i)
    vec(P_i)ᵀ`` indexed ``[(a, d), (b, c)]`` and ``V = U + Uᵀ`` (symmetric), the swap
    sum ``U[(a,d),(b,c)] + U[(b,d),(a,c)] + U[(a,c),(b,d)] + U[(b,c),(a,d)]`` is
    ``V[(a,d),(b,c)] + V[(a,c),(b,d)]``: the rows of t's coordinates ``(a, b)`` need the
    rows ``(a, ·)`` of ``V`` only, which are built and gathered one slab of ``a`` at a
    time (:func:`_slabs`: about 2¹⁵ entries, in cache, while ``r·ru²`` is below that; one
    ``a`` per slab above)."""
    P = np.stack([NA @ u.K.T, NA @ u.N.T, KA @ u.K.T, KA @ u.N.T]) * (t.c * u.c)
    Q = np.stack([t.K @ BN, t.K @ BK, t.N @ BN, t.N @ BK])
    rt, ru = P.shape[1], P.shape[2]
    P, Q = P.reshape(4, rt * ru), Q.reshape(4, rt * ru)
    left, right = np.concatenate([Q, P]), np.concatenate([P, Q])
    cols = _pairs((ru,))[2][None, :]
    for v0, v1, r0, r1, first, second, rows in _slabs(rt, ru):
        V = (left[:, v0:v1].T @ right).ravel()
        block = np.take(V, first)
        block += np.take(V, second)
        block *= rows
        block *= cols
        out[r0:r1] += block


#: entries of ``V`` per slab of :func:`_symmetric_pair` (256 KiB; measured: 2¹⁵ against
#: 2¹³ … 2¹⁹, docs/lmi.md "Structured interior point")
_SLAB = 1 << 15


@lru_cache(maxsize=8)
def _slabs(rt: int, ru: int) -> tuple[tuple, ...]:
    """The slabs of :func:`_symmetric_pair`: for consecutive ``a`` in ``[a0, a1)``, the rows
    ``[v0, v1)`` of ``V``, the rows ``[r0, r1)`` of t's coordinates ``(a ≤ b)`` with those
    ``a``, the flat indices into the slab of ``V[(a,d),(b,c)]`` and ``V[(a,c),(b,d)]`` for
    u's coordinates ``(c ≤ d)``, and the weights of t's coordinates (½ for each diagonal
    one; u's are those of :func:`_pairs`)."""
    a, b = np.triu_indices(rt)
    c, d = (v[None, :] for v in np.triu_indices(ru))
    step = max(1, _SLAB // (ru * rt * ru))
    dtype = np.int32 if step * ru * rt * ru < 2**31 else np.int64
    slabs = []
    for a0 in range(0, rt, step):
        rows = np.flatnonzero((a >= a0) & (a < a0 + step))
        la, lb = (a[rows] - a0)[:, None], b[rows][:, None]
        first = (((la * ru + d) * rt + lb) * ru + c).astype(dtype)
        second = (((la * ru + c) * rt + lb) * ru + d).astype(dtype)
        weights = np.where(la + a0 == lb, 0.5, 1.0)
        for v in (first, second, weights):
            v.setflags(write=False)
        slabs.append((a0 * ru, min(rt, a0 + step) * ru, int(rows[0]), int(rows[-1]) + 1,
                      first, second, weights))
    return tuple(slabs)


@lru_cache(maxsize=64)
def _layout(shape: tuple[int, ...]):
    """Flat indices of each coordinate's ``(a, b)`` and ``(b, a)`` (None for a general
    variable) in the ``p·q`` index of a basis matrix, and the coordinates' weights."""
    a, b, w = _pairs(shape)
    q = shape[-1]
    return a * q + b, (b * q + a if len(shape) == 1 else None), w


def _gather(F: np.ndarray, rows, cols) -> np.ndarray:
    ab, ba, wr = rows
    cd, dc, wc = cols
    G = F[ab] if ba is None else F[ab] + F[ba]
    H = G[:, cd] if dc is None else G[:, cd] + G[:, dc]
    return H * wr[:, None] * wc[None, :]


def _schur(sdp: StructuredSDP, Zi: list[np.ndarray], Y: list[np.ndarray]) -> np.ndarray:
    """``M_kl = Σ_b tr(A_bk Z_b⁻¹ A_bl Y_b)``."""
    off = sdp.offsets()
    idx = [_layout(s) for s in sdp.shapes]
    M = np.zeros((sdp.nvar, sdp.nvar))
    ns = sdp.nscalar
    for blk, A, B in zip(sdp.blocks, Zi, Y, strict=True):
        if blk.dense is not None:
            D = blk.dense.reshape(sdp.nvar, -1)
            M += D @ np.matmul(np.matmul(A, blk.dense), B).reshape(sdp.nvar, -1).T
            continue
        for t in blk.terms:
            rt = slice(off[t.group], off[t.group + 1])
            for u in blk.terms:
                ru = slice(off[u.group], off[u.group + 1])
                _term_pair(t, u, A, B, idx[t.group], idx[u.group], M[rt, ru])
        if not ns:
            continue
        C = np.matmul(np.matmul(A, blk.scalars), B)            # A D_s B
        M[off[-1]:, off[-1]:] += np.einsum("sij,tji->st", C, blk.scalars)
        for t in blk.terms:
            rt = slice(off[t.group], off[t.group + 1])
            col = np.stack([_coords(sdp.shapes[t.group], t.c * t.K @ (Cs + Cs.T) @ t.N.T)
                            for Cs in C], axis=1)
            M[rt, off[-1]:] += col
            M[off[-1]:, rt] += col.T
    return (M + M.T) / 2


_DPOTRF, _DPOTRS, _DTRTRS = sla.lapack.dpotrf, sla.lapack.dpotrs, sla.lapack.dtrtrs
_DSYEVR = sla.lapack.dsyevr


def _tri_solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``L⁻¹ B`` for a lower triangular ``L`` (LAPACK dtrtrs, without scipy's checks)."""
    x, info = _DTRTRS(L, B, lower=1)
    if info:
        raise np.linalg.LinAlgError(f"dtrtrs: info {info}")
    return x


def _chol_solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``(L Lᵀ)⁻¹ B`` from a lower Cholesky factor (LAPACK dpotrs)."""
    x, info = _DPOTRS(L, B, lower=1)
    if info:
        raise np.linalg.LinAlgError(f"dpotrs: info {info}")
    return x


def _chol(Z: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of ``Z ≻ 0`` (LAPACK dpotrf; the upper triangle is left as
    it was, which dpotrs and dtrtrs do not read)."""
    c, info = _DPOTRF(Z, lower=1, clean=0)
    if info or not math.isfinite(c[-1, -1]):  # a NaN reaches the last pivot
        raise np.linalg.LinAlgError(f"dpotrf: info {info} (not positive definite, or NaN)")
    return c


def _max_step(L: np.ndarray, dZ: np.ndarray) -> float:
    """Largest α ≤ 1e30 with ``Z + α dZ ⪰ 0``, ``L`` the lower Cholesky factor of Z ≻ 0."""
    W = _tri_solve(L, _tri_solve(L, dZ).T)
    lam = _least_eigenvalue((W + W.T) / 2)
    return 1e30 if lam >= 0 else -1.0 / lam


def _least_eigenvalue(W: np.ndarray) -> float:
    """The least eigenvalue of a symmetric ``W`` (LAPACK dsyevr, that one only)."""
    w, _, found, _, info = _DSYEVR(W, compute_v=0, range="I", il=1, iu=1)
    if info or found != 1 or not math.isfinite(w[0]):
        raise np.linalg.LinAlgError(f"dsyevr: info {info} (or a NaN)")
    return float(w[0])


def _sym(M: np.ndarray) -> np.ndarray:
    return (M + M.T) / 2


def _options(options: dict[str, Any] | None) -> dict[str, Any]:
    opts = dict(OPTIONS)
    for k, v in (options or {}).items():
        if k not in OPTIONS:
            raise OptionError(f"unknown option {k!r} of the structured interior-point "
                              f"solver; known: {sorted(OPTIONS)}")
        opts[k] = v
    return opts


#: refinement steps of each Newton solve: the step, and the predictor
_REFINE, _REFINE_PREDICTOR = 2, 0
#: an "optimal_inaccurate" end: primal residual, dual residual, complementarity
#: ⟨Z, Y⟩ / (1 + |qᵀx|); the primal-dual gap is in the report for the caller to judge
_REDUCED_PRIMAL, _REDUCED_FEAS, _REDUCED_GAP = 1e-7, 1e-4, 1e-5
#: the relative primal-dual gap up to which a stalled solve at a feasible primal point is
#: still returned ("optimal_inaccurate", the gap in the report)
_STALLED_GAP = 1e-3
#: iterations without progress (:func:`_stalled`) that end the solve
_STALL = 5


#: the largest ratio :func:`_start` takes (η ≤ 1e8, below the dual size of 1e10 that
#: :func:`_classify` reads as divergence)
_ETA_RATIO_MAX = 1e7


@dataclass
class _Iterate:
    x: np.ndarray
    Z: list[np.ndarray]
    Y: list[np.ndarray]


def _start(sdp: StructuredSDP, q: np.ndarray) -> _Iterate:
    """``x = 0``, ``Z = ζ I``, ``Y = η I``: ζ ten times the constants' largest entry (at
    least 10); η ten times the largest of 1, the objective's entries and the ratios
    ``q_k / 𝒜*(I)_k`` of the coordinates where both have one sign and ``I`` reaches
    above 1e-12 of its largest reach (at most :data:`_ETA_RATIO_MAX`): the size a
    multiple of ``I`` needs to meet those dual equations, so that scaling the
    coefficients scales the dual start with the dual solution (docs/lmi.md, "Structured
    interior point")."""
    scale_b = max([1.0] + [float(np.abs(b.G0).max(initial=0.0)) for b in sdp.blocks])
    zeta = 10.0 * scale_b
    reach = _adjoint(sdp, [np.eye(b.G0.shape[0]) for b in sdp.blocks])
    need = np.asarray(q, dtype=float)
    seen = (need * reach > 0) & (np.abs(reach) > 1e-12 * np.abs(reach).max(initial=0.0))
    ratio = min(float((need[seen] / reach[seen]).max(initial=0.0)), _ETA_RATIO_MAX)
    eta = 10.0 * max(1.0, float(np.abs(need).max(initial=0.0)), ratio)
    return _Iterate(np.zeros(sdp.nvar), [zeta * np.eye(b.G0.shape[0]) for b in sdp.blocks],
                    [eta * np.eye(b.G0.shape[0]) for b in sdp.blocks])


def _direction(sdp, chol, Zi, it: _Iterate, rp, rd, target: float, corr, refine: int):
    """HKM Newton direction for ``Z Y = target·I`` (``corr``: Mehrotra's second-order
    term ``sym(Z⁻¹ ΔZ_a ΔY_a)`` per block, or None), ``refine`` steps of iterative
    refinement against the operator."""
    Rc = [target * zi - y - _sym(zi @ r @ y) - (0.0 if corr is None else c)
          for zi, y, r, c in zip(Zi, it.Y, rp, corr or [None] * len(Zi), strict=True)]
    h = _adjoint(sdp, Rc) - rd
    dx = _chol_solve(chol, h)
    for _ in range(refine):   # iterative refinement against the operator itself
        Mdx = _adjoint(sdp, [_sym(zi @ a @ y) for zi, a, y in
                             zip(Zi, _apply(sdp, dx), it.Y, strict=True)])
        dx = dx + _chol_solve(chol, h - Mdx)
    dZ = [a + r for a, r in zip(_apply(sdp, dx), rp, strict=True)]
    dY = [target * zi - y - _sym(zi @ dz @ y) - (0.0 if corr is None else c)
          for zi, y, dz, c in zip(Zi, it.Y, dZ, corr or [None] * len(Zi), strict=True)]
    return dx, dZ, dY


def _steps(LZ, LY, dZ, dY) -> tuple[float, float]:
    """Primal and dual step limits; ``LZ``, ``LY`` the Cholesky factors of the iterate."""
    ap = min([_max_step(z, d) for z, d in zip(LZ, dZ, strict=True)] + [1e30])
    ad = min([_max_step(y, d) for y, d in zip(LY, dY, strict=True)] + [1e30])
    return ap, ad


def _factor(M: np.ndarray):
    """Cholesky of the Schur complement, with a static regularisation if it is needed."""
    d = np.abs(np.diag(M))
    floor = 1e-14 * max(1.0, float(d.max(initial=0.0)))
    reg = 0.0
    for _ in range(6):
        try:
            return _chol(M if reg == 0.0 else M + np.diag(reg * np.maximum(d, floor)))
        except np.linalg.LinAlgError:
            reg = 1e-14 if reg == 0.0 else reg * 100.0
    raise np.linalg.LinAlgError("Schur complement not positive definite")


def _measures(sdp, q, it: _Iterate):
    G = _apply(sdp, it.x)
    rp = [b.G0 + g - z for b, g, z in zip(sdp.blocks, G, it.Z, strict=True)]
    rd = q - _adjoint(sdp, it.Y)
    pobj = float(q @ it.x)
    dobj = -sum(float(np.sum(b.G0 * y)) for b, y in zip(sdp.blocks, it.Y, strict=True))
    return rp, rd, pobj, dobj


def solve(sdp: StructuredSDP, q: np.ndarray, options: dict[str, Any] | None = None
          ) -> dict[str, Any]:
    """Solve the structured SDP for the objective ``qᵀx`` (options: :data:`OPTIONS`).

    Returns the conic layer's result dict. ``status``: ``"optimal"`` when the relative
    gap and the residuals meet the tolerances; ``"optimal_inaccurate"`` when the
    iterations end otherwise (the limit, no progress for :data:`_STALL` iterations,
    diverging iterates, a failed factorisation) at an iterate — the best one seen —
    whose primal residual is at most 1e-7 of the data's size, whose dual residual is at
    most :data:`_REDUCED_FEAS`, and whose complementarity is at most
    :data:`_REDUCED_GAP` or relative primal-dual gap at most :data:`_STALLED_GAP` (the
    report has the gap, the complementarity and both residuals for the caller to judge);
    ``"infeasible_inaccurate"`` when the dual iterates grow without the primal residual
    closing (no certificate); ``"solver_error"`` otherwise (``x`` None then).
    """
    opts = _options(options)
    if not sdp.blocks:
        raise SolverError("the structured SDP has no block", status="solver_error")
    t0 = time.perf_counter()
    q = np.asarray(q, dtype=float)
    it = _start(sdp, q)
    scale = (sum(b.G0.shape[0] for b in sdp.blocks),
             1.0 + max(float(np.abs(b.G0).max(initial=0.0)) for b in sdp.blocks),
             1.0 + float(np.abs(q).max(initial=0.0)))
    hist: list[dict[str, float]] = []
    best: tuple[float, _Iterate, dict[str, float]] | None = None
    status = "solver_error"
    trajectory: list[np.ndarray] = []
    for k in range(int(opts["max_iter"]) + 1):
        rp, rd, h = _measure(sdp, q, it, scale)
        hist.append(h)
        if opts["trajectory"] and h["pres"] <= _REDUCED_PRIMAL:
            trajectory.append(it.x)
        if best is None or _merit(h) <= best[0]:
            best = (_merit(h), it, h)
        if _converged(h, opts):
            status = "optimal"
            break
        if (h["pres"] <= opts["tol_feas"] and h["compl"] <= opts["tol_gap_rel"]
                or k == opts["max_iter"] or _stalled(hist) or _diverged(hist)):
            break  # at a feasible complementary point only the dual residual is left
        try:
            step = _iteration(sdp, it, rp, rd, h["mu"], opts["step"])
        except (np.linalg.LinAlgError, ValueError):  # a singular or non-finite system
            break
        if step is None:
            break
        it = step
    if status != "optimal":
        _, it, h = best
        status = _classify(h, it, bool(opts["primal_only"]))
    ok = status in ("optimal", "optimal_inaccurate")
    report = {"solver": "structured IPM", "iterations": len(hist) - 1, "status": status,
              "primal_objective": h["pobj"], "dual_objective": h["dobj"],
              "primal_residual": h["pres"], "dual_residual": h["dres"], "gap": h["gap"],
              "relative_gap": h["rgap"], "complementarity": h["compl"]}
    return {"status": status, "x": it.x.copy() if ok else None,
            "duals": [y.copy() for y in it.Y] if ok else None,
            "compile_time": 0.0, "solve_time": time.perf_counter() - t0, "report": report,
            **({"trajectory": trajectory} if opts["trajectory"] else {})}


def _measure(sdp, q, it: _Iterate, scale: tuple[int, float, float]):
    """Residuals and the figures of the stopping rules at ``it``; ``scale`` is the total
    block size and the sizes the primal and dual residuals are relative to."""
    rp, rd, pobj, dobj = _measures(sdp, q, it)
    nm, bnorm, cnorm = scale
    mu = sum(float(np.sum(z * y)) for z, y in zip(it.Z, it.Y, strict=True)) / nm
    gap = abs(pobj - dobj)
    h = {"pobj": pobj, "dobj": dobj, "mu": mu, "gap": gap,
         "pres": max(float(np.abs(r).max(initial=0.0)) for r in rp) / bnorm,
         "dres": float(np.abs(rd).max(initial=0.0)) / cnorm,
         "rgap": gap / (1.0 + abs(pobj) + abs(dobj)), "compl": mu * nm / (1.0 + abs(pobj))}
    return rp, rd, h


def _converged(h: dict[str, float], opts: dict[str, Any]) -> bool:
    return max(h["pres"], h["dres"]) <= opts["tol_feas"] and (
        h["rgap"] <= opts["tol_gap_rel"] or h["gap"] <= opts["tol_gap_abs"])


def _merit(h: dict[str, float]) -> float:
    """Which iterate to return when the solve does not converge: a primal-feasible one
    first, then the smallest of gap, complementarity and dual residual."""
    if not all(math.isfinite(v) for v in h.values()):
        return math.inf
    spread = max(min(h["rgap"], h["compl"]), h["dres"])
    return spread if h["pres"] <= _REDUCED_PRIMAL else 1.0 + h["pres"] + spread


def _classify(h: dict[str, float], it: _Iterate, primal_only: bool = False) -> str:
    if h["pres"] <= _REDUCED_PRIMAL and (primal_only or h["dres"] <= _REDUCED_FEAS and (
            h["compl"] <= _REDUCED_GAP or h["rgap"] <= _STALLED_GAP)):
        return "optimal_inaccurate"
    if h["pres"] > 1e-3 and max(float(np.abs(y).max()) for y in it.Y) > 1e10:
        return "infeasible_inaccurate"
    return "solver_error"


def _stalled(hist: list[dict[str, float]]) -> bool:
    """No halving of the complementarity and no change of the objective beyond 1e-9
    relative over the last :data:`_STALL` iterations."""
    if len(hist) <= _STALL:
        return False
    old, new = hist[-1 - _STALL], hist[-1]
    moved = abs(new["pobj"] - old["pobj"]) > 1e-9 * (1.0 + abs(new["pobj"]))
    return new["compl"] > 0.5 * old["compl"] and not moved


def _diverged(hist: list[dict[str, float]]) -> bool:
    """The primal residual a thousand times above its lowest value, or the objective
    beyond 1e12 times its first size: the iterates leave every bounded region."""
    low = min(h["pres"] for h in hist)
    big = 1e12 * (1.0 + abs(hist[0]["pobj"]) + abs(hist[0]["dobj"]))
    return hist[-1]["pres"] > 1e3 * max(low, 1e-10) or abs(hist[-1]["pobj"]) > big


def _iteration(sdp, it: _Iterate, rp, rd, mu: float, frac: float) -> _Iterate | None:
    """One Mehrotra predictor-corrector step."""
    LZ = [_chol(z) for z in it.Z]  # shared by predictor and corrector
    LY = [_chol(y) for y in it.Y]
    Zi = [_sym(_chol_solve(L, np.eye(L.shape[0]))) for L in LZ]
    chol = _factor(_schur(sdp, Zi, it.Y))
    nm = sum(z.shape[0] for z in it.Z)
    dx, dZ, dY = _direction(sdp, chol, Zi, it, rp, rd, 0.0, None, _REFINE_PREDICTOR)
    ap, ad = _steps(LZ, LY, dZ, dY)
    ap, ad = min(1.0, ap), min(1.0, ad)
    mu_aff = sum(float(np.sum((z + ap * a) * (y + ad * b)))
                 for z, a, y, b in zip(it.Z, dZ, it.Y, dY, strict=True)) / nm
    sigma = min(1.0, max(0.0, mu_aff / mu)) ** 3 if mu > 0 else 0.0
    corr = [_sym(zi @ a @ b) for zi, a, b in zip(Zi, dZ, dY, strict=True)]
    dx, dZ, dY = _direction(sdp, chol, Zi, it, rp, rd, sigma * mu, corr, _REFINE)
    ap, ad = _steps(LZ, LY, dZ, dY)
    ap, ad = min(1.0, frac * ap), min(1.0, frac * ad)
    if not (math.isfinite(ap) and math.isfinite(ad)) or max(ap, ad) < 1e-12 or not (
            np.all(np.isfinite(dx))):
        return None
    return _Iterate(it.x + ap * dx, [z + ap * d for z, d in zip(it.Z, dZ, strict=True)],
                    [y + ad * d for y, d in zip(it.Y, dY, strict=True)])
