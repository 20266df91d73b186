"""A certified lower bound on the optimum of a solved cvxpy LMI program (weak duality).

For ``min t`` subject to affine constraints (PSD, ``≤ 0``, ``= 0``), the solver's duals
are moved until the Lagrangian's coefficients vanish (:func:`..duality.repair_duals`, the
same repair the LMI γ problem uses); the bound stands when the moved duals stay in their
cones. The affine coefficients come from cvxpy's gradients of each constraint's
expression.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..duality import repair_duals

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


def _affine(expr, coords, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(E0, G)`` with ``vec E(x) = E0 + G θ`` in the free parameters θ (Fortran vec),
    ``theta`` their values at the solution."""
    grads = expr.grad
    value = np.asarray(expr.value, dtype=float).ravel(order="F")
    blocks = []
    for v, S in coords:
        g = grads.get(v)
        if g is None:
            blocks.append(np.zeros((value.size, S.shape[1])))
            continue
        g = np.asarray(g.todense() if hasattr(g, "todense") else g, dtype=float)
        blocks.append(g.reshape(S.shape[0], value.size).T @ S)  # cvxpy: (variable, expr)
    G = np.hstack(blocks)
    return value - G @ theta, G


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
        E0, G = _affine(expr, coords, theta)
        dual = np.asarray(c.dual_value, dtype=float)
        if kind == "psd":  # the constant term as a matrix (duality.Part)
            E0 = np.ascontiguousarray(E0.reshape(expr.shape, order="F"))
        parts.append((kind, E0, G, dual, expr.shape))
    return _repair(parts, grad_t, theta)


def _repair(parts, grad_t, theta) -> tuple[float | None, dict[str, Any]]:
    """The bound of :func:`..duality.repair_duals`, less the coefficients rounding leaves
    (bounded with ten times the solution's parameters, as the γ problem's bound does)."""
    weights = 10.0 * np.maximum(np.abs(theta), 1.0)
    bound, worst, left = repair_duals(parts, grad_t, weights, CONE_MARGIN)
    slack = float(np.abs(left) @ weights)
    log = {"bound": bound - slack, "min_eig": worst, "residual_term": slack}
    if worst > CONE_MARGIN:
        return bound - slack, log
    return None, {**log, "reason": "the moved duals leave their cones"}
