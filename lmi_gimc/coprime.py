"""Left coprime factors of the internal model: the residual of GIMC for any plant.

GIMC measures the residual ``f = M̃ y − Ñ u`` of a left coprime factorisation
``G_N = M̃^{-1} Ñ`` (Zhou & Ren 2001). It is realised as an observer of ``G_N``::

    x̂' = A x̂ + B u − L f,     f = y − C x̂ − D u

so that ``M̃ = (A + L C, L, C, I)`` and ``Ñ = (A + L C, B + L D, C, D)`` (from the
estimation error ``e = x − x̂``: ``e' = (A + L C) e + L d`` and ``f = C e + d`` for an output
disturbance ``d``). For a stable ``G_N`` the gain is ``L = 0``: ``M̃ = I``, ``Ñ = G_N`` and
the internal model runs open loop (the paper's GIMC). For an unstable ``G_N`` it is the
gain of the normalised left coprime factorisation (``M̃ M̃~ + Ñ Ñ~ = I``), from the filter
Riccati equation; ``A + L C`` is then stable, and so are ``M̃`` and ``Ñ``.
"""

from __future__ import annotations

from typing import NamedTuple

import control as ct
import numpy as np
import scipy.linalg as sla

from .errors import SystemError_
from .systems import as_statespace, is_continuous, is_stable, ss_matrices, statespace

__all__ = ["residual_gain", "left_coprime", "CoprimeFactors"]


class CoprimeFactors(NamedTuple):
    """``G_N = M̃^{-1} Ñ`` with stable ``M̃`` (ny×ny) and ``Ñ`` (ny×nu); ``L`` the observer
    gain that realises the residual ``f = M̃ y − Ñ u``."""

    M: ct.StateSpace
    N: ct.StateSpace
    L: np.ndarray


def _filter_gain(A, B, C, D, continuous: bool) -> np.ndarray:
    """The normalised-coprime observer gain (filter Riccati equation with ``R = I + D Dᵀ``)."""
    R = np.eye(C.shape[0]) + D @ D.T
    S = B @ D.T
    if continuous:
        Z = sla.solve_continuous_are(A.T, C.T, B @ B.T, R, s=S)
        return -np.linalg.solve(R, (Z @ C.T + S).T).T
    Z = sla.solve_discrete_are(A.T, C.T, B @ B.T, R, s=S)
    return -np.linalg.solve(R + C @ Z @ C.T, (A @ Z @ C.T + S).T).T


def residual_gain(G_N) -> np.ndarray:
    """The observer gain ``L`` of the GIMC residual: zero for a stable ``G_N``, else the
    normalised left coprime factorisation's (``A + L C`` stable).

    Raises :class:`SystemError_` when ``G_N`` has an unstable mode its output does not see
    or one on the stability boundary that its input does not reach (no stabilising
    solution of the filter Riccati equation, hence no stable residual).
    """
    G = as_statespace(G_N, name="G_N")
    A, B, C, D = ss_matrices(G)
    if is_stable(G):
        return np.zeros((A.shape[0], C.shape[0]))
    try:
        L = _filter_gain(A, B, C, D, is_continuous(G))
    except (np.linalg.LinAlgError, ValueError) as err:
        raise SystemError_(f"G_N is unstable and has no stable left coprime factorisation "
                           f"(an unstable mode the output does not see, or a mode on the "
                           f"stability boundary the input does not reach): {err}") from err
    if not is_stable(statespace(A + L @ C, L, C, np.eye(C.shape[0]), G.dt)):
        raise SystemError_("G_N is unstable and its residual observer A + L C is not "
                           "stable: an unstable mode the output does not see")
    return L


def left_coprime(G_N) -> CoprimeFactors:
    """The factors ``M̃, Ñ`` of the GIMC residual and the gain ``L`` (:func:`residual_gain`)."""
    G = as_statespace(G_N, name="G_N")
    A, B, C, D = ss_matrices(G)
    L = residual_gain(G)
    ny = C.shape[0]
    if not L.any():
        I = statespace(np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((ny, 0)), np.eye(ny), G.dt)
        return CoprimeFactors(I, G, L)
    M = statespace(A + L @ C, L, C, np.eye(ny), G.dt)
    N = statespace(A + L @ C, B + L @ D, C, D, G.dt)
    return CoprimeFactors(M, N, L)
