"""Weak-duality lower bounds from approximate duals, shared by the LMI γ problem and the
multiobjective programs.

For ``minimise cᵀx`` subject to affine constraints ``E_i(x) = E_i0 + Σ_k x_k E_ik`` in a
cone (PSD ``⪰ 0``, ``≤ 0`` or ``= 0``), every feasible x has ``cᵀx ≥ L(x)`` with

    L(x) = cᵀx − Σ_PSD ⟨Λ_i, E_i(x)⟩ + Σ_≤ ⟨λ_i, E_i(x)⟩ + Σ_= ⟨μ_i, E_i(x)⟩

for any ``Λ_i ⪰ 0``, ``λ_i ≥ 0``, μ free. :func:`repair_duals` moves a solver's duals by the
least-squares correction in the span each allows (``F(I + D)Fᵀ`` for ``Λ = FFᵀ``,
``λ∘(1 + d)``, ``μ + δ``) so that L's coefficients vanish; L's constant is then a lower
bound on the optimum, up to the coefficients rounding leaves (``Σ_k x_k left_k``), and
valid when the moved duals stay in their cones.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Part", "repair_duals"]

#: relative singular-value cut of the scaled least-squares correction
_RCOND = 1e-15
#: sign of each kind of constraint's term in the Lagrangian
_SIGN = {"psd": -1.0, "le": 1.0, "eq": 1.0}

#: ``(kind, E0, G, dual, shape)``: the constant term ``E0`` (a matrix for a PSD part, a
#: vector otherwise), ``G`` of shape (entries, variables) whose column k is ``vec E_k``
#: (a PSD part's ``E_k`` read back in C order, so symmetric), the solver's dual and the
#: constraint's shape
Part = tuple[str, np.ndarray, np.ndarray, np.ndarray, tuple[int, ...]]


def _sym(M: np.ndarray) -> np.ndarray:
    return (M + M.T) / 2


def _correction(kind: str, G: np.ndarray, dual: np.ndarray, shape):
    """``(W, base)``: the rows ``W_k`` whose Gram matrix maps a correction ``y`` to the
    change of the Lagrangian's coefficients, and the dual it corrects (``F`` of
    ``Λ = FFᵀ`` for a PSD block, the vector otherwise)."""
    if kind == "psd":
        m = shape[0]
        w, V = np.linalg.eigh(_sym(dual.reshape(m, m)))
        F = V * np.sqrt(np.maximum(w, 0.0))
        # H_k = Fᵀ E_k F: D = Σ y_l H_l moves ⟨E_k, F D Fᵀ⟩ = ⟨H_k, D⟩ by (H Hᵀ y)_k
        H = np.matmul(np.matmul(F.T, G.T.reshape(-1, m, m)), F)
        return H.reshape(H.shape[0], -1), F
    lam = dual.ravel(order="F")
    if kind == "le":
        lam = np.maximum(lam, 0.0)
        return (G * lam[:, None]).T, lam  # λ∘(1 + d), d ∝ Σ y_l λ∘G_l
    return G.T, lam  # μ + δ, δ ∝ Σ y_l G_l


def _moved(kind: str, W: np.ndarray, base: np.ndarray, y: np.ndarray):
    """``(the moved dual, least eigenvalue of its cone's factor)``; a PSD dual as a
    matrix."""
    if kind == "psd":
        k = base.shape[1]
        D = (y @ W).reshape(k, k)
        worst = float(np.linalg.eigvalsh(_sym(D))[0]) + 1.0 if k else math.inf
        return base @ (np.eye(k) + D) @ base.T, worst
    step = -_SIGN[kind] * (y @ W)
    if kind == "le":
        return base * (1.0 + step), float(np.min(1.0 + step)) if step.size else math.inf
    return base + step, math.inf


def _least_squares(M: np.ndarray, r: np.ndarray, scaled: bool) -> np.ndarray:
    """Least-squares ``y`` of ``M y = r`` (M symmetric positive semidefinite) through the
    eigenvalues of ``D M D``, refined twice; ``scaled``: ``D`` makes the diagonal one and
    eigenvalues below :data:`_RCOND` of the largest are cut (the variables'
    coefficients can span decades, which an unscaled solve truncates), else ``D = I``
    and the cut is LAPACK's least-squares default, ``ε·size``."""
    diag = np.diag(M)
    d = 1.0 / np.sqrt(np.where(diag > 0, diag, 1.0)) if scaled else np.ones(diag.size)
    Ms = M * d[:, None] * d[None, :]
    rcond = _RCOND if scaled else np.finfo(float).eps * max(diag.size, 1)
    try:
        lam, V = np.linalg.eigh(Ms)
        keep = lam > rcond * max(float(lam[-1]) if lam.size else 0.0,
                                 np.finfo(float).tiny)
        V, lam = V[:, keep], lam[keep]

        def solve(v: np.ndarray) -> np.ndarray:
            return d * (V @ ((V.T @ (d * v)) / lam))
    except np.linalg.LinAlgError:  # no convergence: the SVD-based least squares
        def solve(v: np.ndarray) -> np.ndarray:
            return d * np.linalg.lstsq(Ms, d * v, rcond=rcond)[0]

    y = solve(r)
    for _ in range(2):  # iterative refinement of the least-squares solution
        y += solve(r - M @ y)
    return y


def _lagrangian(cols, c: np.ndarray, y: np.ndarray) -> tuple[float, float, np.ndarray]:
    """``(bound, least cone eigenvalue, coefficients left)`` of the duals moved by y."""
    bound, left, worst = 0.0, np.array(c, dtype=float), math.inf
    for kind, W, base, E0, G in cols:
        Z, w = _moved(kind, W, base, y)
        worst = min(worst, w)
        if kind == "psd":
            bound -= float(np.sum(E0 * Z))
            left -= G.T @ Z.ravel()
        else:
            bound += _SIGN[kind] * float(E0 @ Z)
            left += _SIGN[kind] * (G.T @ Z)
    return bound, worst, left


def repair_duals(parts: list[Part], c: np.ndarray, weights: np.ndarray | None = None,
                 min_eig: float = 0.0) -> tuple[float, float, np.ndarray]:
    """``(bound, least cone eigenvalue of the moved duals, coefficients left)`` for
    ``minimise cᵀx`` over ``parts`` (module docstring).

    The correction is solved unscaled and Jacobi-scaled (:func:`_least_squares`); the one
    returned keeps its duals' cone eigenvalue at least ``min_eig`` if either does, and
    then has the larger ``bound − |left|·weights`` (``weights``: a bound on ``|x|`` at the
    optimum, ones by default)."""
    cols = [(kind, *_correction(kind, G, dual, shape), E0, G)
            for kind, E0, G, dual, shape in parts]
    r = np.array(c, dtype=float)
    for kind, W, base, _, G in cols:
        if kind == "psd":  # ⟨E_k, FFᵀ⟩ = tr(Fᵀ E_k F)
            r -= W @ np.eye(base.shape[1]).ravel()
        else:
            r += _SIGN[kind] * (G.T @ base)
    M = sum(W @ W.T for _, W, *_ in cols)
    w = np.ones(r.size) if weights is None else np.asarray(weights, dtype=float)
    best, score = None, None
    for scaled in (False, True):
        out = _lagrangian(cols, c, _least_squares(M, r, scaled))
        key = (out[1] >= min_eig, out[0] - float(np.abs(out[2]) @ w))
        if best is None or key > score:
            best, score = out, key
    return best
