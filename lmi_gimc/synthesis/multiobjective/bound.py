"""A certified lower bound on the optimum of a solved cvxpy LMI program (weak duality).

For ``min t`` subject to affine constraints ``E_c(x) ⪰ 0`` (PSD), ``E_c(x) ≤ 0`` and
``E_c(x) = 0``, every feasible x has ``t ≥ L(x) = Σ_k g_k x_k + g_0`` with

    L(x) = t − Σ_PSD ⟨Λ_c, E_c(x)⟩ + Σ_≤ ⟨λ_c, E_c(x)⟩ + Σ_= ⟨μ_c, E_c(x)⟩

for any ``Λ_c ⪰ 0``, ``λ_c ≥ 0``, μ free; when the coefficients ``g_k`` vanish, ``g_0``
bounds the optimum from below. The solver's duals are moved to make them vanish (the
least-squares correction in the span each dual allows: ``F(I + D)Fᵀ`` for ``Λ = FFᵀ``,
``λ∘(1 + d)``, ``μ + δ``), as :func:`lmi_gimc.synthesis.lmi.gamma._repaired_dual` does
for the γ problem; the bound stands when the moved duals stay in their cones. The affine
coefficients come from cvxpy's gradients of each constraint's expression.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["dual_lower_bound"]

#: least eigenvalue of ``I + D`` (and of ``1 + d``) for the moved duals to count
CONE_MARGIN = 1e-3


def _coordinates(variables) -> list[tuple[Any, np.ndarray]]:
    """Per variable, the matrix mapping its free parameters to its entries (Fortran
    order): the upper-triangle pairs of a symmetric variable, every entry otherwise."""
    out = []
    for v in variables:
        size = int(np.prod(v.shape)) if v.shape else 1
        if v.is_symmetric() and len(v.shape) == 2 and v.shape[0] > 1:
            n = v.shape[0]
            iu, ju = np.triu_indices(n)
            S = np.zeros((size, iu.size))
            S[iu + n * ju, np.arange(iu.size)] = 1.0
            S[ju + n * iu, np.arange(iu.size)] = 1.0
        else:
            S = np.eye(size)
        out.append((v, S))
    return out


def _affine(expr, coords) -> tuple[np.ndarray, np.ndarray]:
    """``(E0, G)`` with ``vec E(x) = E0 + G θ`` in the free parameters θ (Fortran vec)."""
    grads = expr.grad
    value = np.asarray(expr.value, dtype=float).ravel(order="F")
    blocks, theta = [], []
    for v, S in coords:
        g = grads.get(v)
        if g is None:
            J = np.zeros((value.size, S.shape[1]))
        else:
            g = np.asarray(g.todense() if hasattr(g, "todense") else g, dtype=float)
            J = g.reshape(S.shape[0], value.size).T @ S  # cvxpy: (variable, expression)
        blocks.append(J)
        theta.append(np.linalg.lstsq(S, np.asarray(v.value, dtype=float).ravel(order="F"),
                                     rcond=None)[0])
    G = np.hstack(blocks)
    th = np.concatenate(theta)
    return value - G @ th, G


def _kind(c) -> str:
    name = type(c).__name__
    return {"PSD": "psd", "Zero": "eq", "Equality": "eq", "NonPos": "le",
            "Inequality": "le"}.get(name, "")


def dual_lower_bound(problem, t) -> tuple[float | None, dict[str, Any]]:
    """Certified lower bound on ``problem``'s optimum (``minimise t``), or None with the
    reason. ``problem`` must be solved (values and duals set)."""
    coords = _coordinates(problem.variables())
    theta = np.concatenate([np.linalg.lstsq(S, np.asarray(v.value, dtype=float).ravel(
        order="F"), rcond=None)[0] for v, S in coords])
    nv = theta.size
    grad_t = np.zeros(nv)
    k = 0
    for v, S in coords:
        if v is t:
            grad_t[k] = 1.0
        k += S.shape[1]
    parts = []
    for c in problem.constraints:
        kind = _kind(c)
        if not kind or c.dual_value is None:
            return None, {"reason": f"constraint {type(c).__name__} without a usable dual"}
        expr = c.args[0] if kind == "psd" else c.expr
        E0, G = _affine(expr, coords)
        dual = np.asarray(c.dual_value, dtype=float)
        parts.append((kind, E0, G, dual, expr.shape))
    return _repair(parts, grad_t, theta)


#: sign of each kind of constraint's term in the Lagrangian
_SIGN = {"psd": -1.0, "le": 1.0, "eq": 1.0}


def _correction(kind: str, G: np.ndarray, dual: np.ndarray, shape):
    """``(W, base)``: the rows ``W_k`` whose Gram matrix maps a correction ``y`` to the
    change of the Lagrangian's coefficients, and the dual it corrects (``F`` of
    ``Λ = FFᵀ`` for a PSD block, the vector otherwise)."""
    if kind == "psd":
        m = shape[0]
        w, V = np.linalg.eigh(0.5 * (dual.reshape(m, m) + dual.reshape(m, m).T))
        F = V * np.sqrt(np.maximum(w, 0.0))
        # row k of Gᵀ is vec(G_k) (Fortran order), read in C order G_kᵀ: only the
        # symmetric part counts. H_k = Fᵀ G_k F; D = Σ y_l H_l moves ⟨H_k, ·⟩ by (H Hᵀ y)_k
        Gk = G.T.reshape(-1, m, m)
        H = np.einsum("ai,kab,bj->kij", F, 0.5 * (Gk + Gk.transpose(0, 2, 1)), F)
        return H.reshape(H.shape[0], -1), F
    lam = dual.ravel(order="F")
    if kind == "le":
        lam = np.maximum(lam, 0.0)
        return (G * lam[:, None]).T, lam  # λ∘(1 + d), d = Σ y_l λ∘G_l
    return G.T, lam  # μ + Σ y_l G_l


def _moved(kind: str, W: np.ndarray, base: np.ndarray, y: np.ndarray):
    """``(vec of the moved dual, least eigenvalue of its cone's factor)``."""
    step = _SIGN[kind] * (y @ W) if y is not None else np.zeros(W.shape[1])
    if kind == "psd":
        k = base.shape[1]
        D = step.reshape(k, k)
        I_D = np.eye(k) + 0.5 * (D + D.T)
        worst = float(np.linalg.eigvalsh(I_D)[0]) if k else math.inf
        return (base @ I_D @ base.T).ravel(order="F"), worst
    if kind == "le":
        return base * (1.0 + step), float(np.min(1.0 + step)) if step.size else math.inf
    return base + step, math.inf


def _repair(parts, grad_t, theta) -> tuple[float | None, dict[str, Any]]:
    """Move the duals so that the Lagrangian's coefficients vanish; the bound and a log."""
    cols = [(kind, *_correction(kind, G, dual, shape), E0, G)
            for kind, E0, G, dual, shape in parts]
    r = grad_t.copy()
    for kind, W, base, _, G in cols:
        r += _SIGN[kind] * (G.T @ _moved(kind, W, base, None)[0])
    M = sum(W @ W.T for _, W, *_ in cols)
    y = np.linalg.lstsq(M, -r, rcond=None)[0]
    for _ in range(2):  # iterative refinement of the least-squares solution
        y += np.linalg.lstsq(M, -r - M @ y, rcond=None)[0]
    bound, left, worst = 0.0, grad_t.copy(), math.inf
    for kind, W, base, E0, G in cols:
        Zv, w = _moved(kind, W, base, y)
        worst = min(worst, w)
        bound += _SIGN[kind] * float(E0 @ Zv)
        left += _SIGN[kind] * (G.T @ Zv)
    # the coefficients left by rounding enter as Σ θ_k left_k: bounded with ten times the
    # solution's parameters, as the γ problem's bound does
    slack = 10.0 * float(np.abs(left) @ np.maximum(np.abs(theta), 1.0))
    log = {"bound": bound - slack, "min_eig": worst, "residual_term": slack}
    if worst > CONE_MARGIN:
        return bound - slack, log
    return None, {**log, "reason": "the moved duals leave their cones"}
