"""Linear-algebra helpers of the LMI method: null spaces, symmetric bases and factors,
batched block matrices, coordinate changes of a plant. Pure numpy."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ...systems import PlantBlocks

__all__ = [
    "null_space", "range_split", "sym", "sqrt_factor", "expand_factor", "cond_psd",
    "basis_pairs", "basis_mats", "triu_index", "similar_plant", "spectral_norm",
    "strict_margin", "affine_coefficients", "sym_from", "batch_block", "transpose_plant",
]


def null_space(M: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """Orthonormal basis of the null space of ``M`` (columns)."""
    rows, cols = M.shape
    if rows == 0:
        return np.eye(cols)
    _, s, vt = np.linalg.svd(M)
    rank = int(np.sum(s > rtol * max(1.0, s[0]))) if s.size else 0
    return vt[rank:].T.copy()


def range_split(J: np.ndarray, n: int, rtol: float = 1e-9) -> tuple[np.ndarray, int]:
    """Orthogonal ``Q = [U, V]`` with ``U`` spanning the range of ``J`` (n rows); rank."""
    if J.size == 0:
        return np.eye(n), 0
    U, s, _ = np.linalg.svd(J, full_matrices=True)
    rank = int(np.sum(s > rtol * max(s[0], 1e-300))) if s.size else 0
    if rank == n:
        return np.eye(n), n
    return U, rank


def sym(M: np.ndarray) -> np.ndarray:
    return (M + M.T) / 2


def sqrt_factor(M: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(sym(M))
    return (V * np.sqrt(np.maximum(w, 0.0))) @ V.T


def expand_factor(M: np.ndarray, floor_rel: float) -> np.ndarray:
    """Symmetric factor ``T`` with ``T Tᵀ = V max(Λ, floor) Vᵀ``, ``floor = floor_rel·λ_max``.

    Used to rescale a variable after a pass (``M = V Λ Vᵀ`` its solution): the solution's
    large directions are normalised to 1, eigenvalues far below the largest — the cone
    boundary (R → singular at the optimum), which the interior-point method resolves well —
    are only scaled as if they were at the floor, so the rescaled data stay well conditioned.
    """
    w, V = np.linalg.eigh(sym(M))
    floor = max(floor_rel * float(np.max(w)) if w.size else 0.0, 1e-300)
    return (V * np.sqrt(np.maximum(w, floor))) @ V.T


def cond_psd(M: np.ndarray) -> float:
    w = np.linalg.eigvalsh(sym(M))
    if w.size == 0:
        return 1.0
    return float(w[-1] / w[0]) if w[0] > 0 else math.inf


@lru_cache(maxsize=64)
def basis_pairs(r: int) -> np.ndarray:
    """Index pairs (i ≤ j) of the symmetric basis of r × r matrices (cached, read-only)."""
    out = np.array([(i, j) for i in range(r) for j in range(i, r)], dtype=int).reshape(-1, 2)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=64)
def basis_mats(r: int) -> np.ndarray:
    """The symmetric basis matrices ``E_ij + E_ji`` (i < j) and ``E_ii`` (cached, read-only)."""
    pairs = basis_pairs(r)
    E = np.zeros((len(pairs), r, r))
    k = np.arange(len(pairs))
    E[k, pairs[:, 0], pairs[:, 1]] = 1.0
    E[k, pairs[:, 1], pairs[:, 0]] = 1.0
    E.setflags(write=False)
    return E


@lru_cache(maxsize=64)
def triu_index(r: int) -> tuple[np.ndarray, np.ndarray]:
    return np.triu_indices(r)


def similar_plant(b: PlantBlocks, G: np.ndarray) -> PlantBlocks:
    """The plant in coordinates ``x = G x̂``."""
    n, nw = b.n, b.nw
    X = np.linalg.solve(G, np.hstack([b.A @ G, b.B1, b.B2]))  # one factorisation
    return PlantBlocks(X[:, :n], X[:, n:n + nw], X[:, n + nw:],
                       b.C1 @ G, b.C2 @ G, b.D11, b.D12, b.D21, b.D22, b.dt)


def spectral_norm(M: np.ndarray) -> float:
    return float(np.linalg.norm(M, 2)) if M.size else 0.0


def strict_margin(eps: float, *mats: np.ndarray) -> float:
    """Strictness margin ``eps·max‖M‖₂`` of an LMI whose data are ``mats``."""
    if eps == 0:
        return 0.0
    return eps * max([1e-300] + [spectral_norm(M) for M in mats])


def affine_coefficients(fun, nvar: int) -> tuple[np.ndarray, np.ndarray]:
    """``fun`` affine and symmetric-valued -> (constant, coefficients (nvar, m, m)).

    ``fun`` takes a batch of decision vectors ``X`` (shape ``(K, nvar)``) and returns the
    batch of matrices ``(K, m, m)``; it is evaluated once, at ``0`` and at the unit vectors.
    """
    out = fun(np.vstack([np.zeros((1, nvar)), np.eye(nvar)]))
    return out[0], out[1:] - out[0][None]


def sym_from(x: np.ndarray, r: int) -> np.ndarray:
    """Symmetric r × r matrices from their upper-triangle entries (row by row); ``x`` is
    ``(..., r(r+1)/2)``, the result ``(..., r, r)``."""
    iu = triu_index(r)
    M = np.zeros(x.shape[:-1] + (r, r))
    M[..., iu[0], iu[1]] = x
    M[..., iu[1], iu[0]] = x
    return M


def batch_block(rows: list[list[np.ndarray]], batch: int) -> np.ndarray:
    """``np.block`` for a batch: every block is ``(batch, r, c)`` or a constant ``(r, c)``."""
    def full(M):
        return np.broadcast_to(M, (batch,) + M.shape[-2:])
    return np.concatenate([np.concatenate([full(M) for M in row], axis=-1) for row in rows],
                          axis=-2)


def transpose_plant(b: PlantBlocks) -> PlantBlocks:
    """The dual plant (w ↔ z, u ↔ y roles swapped); ‖lft(Pᵀ, Kᵀ)‖ = ‖lft(P, K)‖."""
    return PlantBlocks(b.A.T, b.C1.T, b.C2.T, b.B1.T, b.B2.T, b.D11.T, b.D21.T, b.D12.T,
                       b.D22.T, b.dt)
