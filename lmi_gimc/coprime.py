"""Left coprime factors of the internal model: the residual of GIMC for any plant.

GIMC measures the residual ``f = M̃ y − Ñ u`` of a left coprime factorisation
``G_N = M̃^{-1} Ñ`` (Zhou & Ren 2001). It is realised with an observer of ``G_N``::

    x̂' = A x̂ + B u − L r,     r = y − C x̂ − D u,     f = H r

so that ``M̃ = (A + L C, L, H C, H)`` and ``Ñ = (A + L C, B + L D, H C, H D)`` (from the
estimation error ``e = x − x̂``: ``e' = (A + L C) e + L d`` and ``r = C e + d`` for an output
disturbance ``d``). For a stable ``G_N``, ``L = 0`` and ``H = I``: ``M̃ = I``, ``Ñ = G_N``
and the internal model runs open loop (the paper's GIMC). For an unstable ``G_N``, ``L``
and ``H`` are those of the normalised left coprime factorisation
(``M̃ M̃~ + Ñ Ñ~ = I``), from the filter Riccati equation; ``A + L C`` is then stable, and
so are ``M̃`` and ``Ñ``.
"""

from __future__ import annotations

from typing import NamedTuple

import control as ct
import numpy as np
import scipy.linalg as sla

from .errors import SystemError_
from .systems import (
    as_statespace,
    is_continuous,
    is_stable,
    ss_matrices,
    stability_margin,
    statespace,
)

__all__ = ["left_coprime", "k0_injection", "CoprimeFactors"]


class CoprimeFactors(NamedTuple):
    """``G_N = M̃^{-1} Ñ`` with stable ``M̃`` (ny×ny) and ``Ñ`` (ny×nu); the observer gain
    ``L`` and output scaling ``H`` that realise the residual ``f = M̃ y − Ñ u``."""

    M: ct.StateSpace
    N: ct.StateSpace
    L: np.ndarray
    H: np.ndarray


def _inverse_sqrt(S: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (S + S.T))
    return (V / np.sqrt(w)) @ V.T


def _observer(A, B, C, D, continuous: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(L, H)`` of the normalised factorisation: the filter Riccati equation with
    ``R = I + D Dᵀ``, and ``H = R^{-1/2}`` (continuous) or ``(R + C Z Cᵀ)^{-1/2}``."""
    R = np.eye(C.shape[0]) + D @ D.T
    S = B @ D.T
    if continuous:
        Z = sla.solve_continuous_are(A.T, C.T, B @ B.T, R, s=S)
        return -np.linalg.solve(R, (Z @ C.T + S).T).T, _inverse_sqrt(R)
    Z = sla.solve_discrete_are(A.T, C.T, B @ B.T, R, s=S)
    V = R + C @ Z @ C.T
    return -np.linalg.solve(V, (A @ Z @ C.T + S).T).T, _inverse_sqrt(V)


def _check_stable(G, A, L, C) -> None:
    """Refuse an observer whose ``A + L C`` is not stable with a margin (a mode on the
    boundary the input does not reach keeps its eigenvalue there)."""
    sys = statespace(A + L @ C, L, C, np.eye(C.shape[0]), G.dt)
    floor = 1e-9 * max(1.0, float(np.linalg.norm(A, 2))) if is_continuous(G) else 1e-9
    if not stability_margin(sys) > floor:
        raise SystemError_("G_N is unstable and its residual observer A + L C is not "
                           "stable: an unstable mode the output does not see, or a mode on "
                           "the stability boundary the input does not reach")


def left_coprime(G_N) -> CoprimeFactors:
    """The normalised left coprime factors ``M̃, Ñ`` of the GIMC residual (module
    docstring); ``M̃ = I``, ``Ñ = G_N``, ``L = 0`` for a stable ``G_N``.

    Raises :class:`SystemError_` when ``G_N`` has an unstable mode its output does not see
    or one on the stability boundary that its input does not reach (no stabilising
    solution of the filter Riccati equation, hence no stable residual).
    """
    G = as_statespace(G_N, name="G_N")
    A, B, C, D = ss_matrices(G)
    ny = C.shape[0]
    if is_stable(G):
        I = statespace(np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((ny, 0)), np.eye(ny), G.dt)
        return CoprimeFactors(I, G, np.zeros((A.shape[0], ny)), np.eye(ny))
    try:
        L, H = _observer(A, B, C, D, is_continuous(G))
    except (np.linalg.LinAlgError, ValueError) as err:
        raise SystemError_(f"G_N is unstable and has no stable left coprime factorisation "
                           f"(an unstable mode the output does not see, or a mode on the "
                           f"stability boundary the input does not reach): {err}") from err
    _check_stable(G, A, L, C)
    M = statespace(A + L @ C, L, H @ C, H, G.dt)
    N = statespace(A + L @ C, B + L @ D, H @ C, H @ D, G.dt)
    return CoprimeFactors(M, N, L, H)


def k0_injection(K0):
    """How the inner control ``v`` enters when K0 is implemented from its normalised left
    coprime factors ``K0 = Ṽ^{-1} Ũ`` (Zhou & Ren): ``Ṽ u = Ũ e + v`` is
    ``u = C_K ξ + D_K e + H_K^{-1} v`` and ``ξ' = A_K ξ + B_K e − L_K H_K^{-1} v`` with the
    observer gain and scaling of :func:`left_coprime` (``L_K = 0``,
    ``H_K = I`` for a stable K0: then ``Ṽ = I``). Returns ``(U_v, X_v)``: ``u += U_v v``,
    ``ξ' += X_v v``."""
    f = left_coprime(K0)
    Hi = np.linalg.inv(f.H)
    return Hi, -f.L @ Hi
