"""The Scherer–Gahinet–Chilali change of variables and the LMIs of each specification.

For a plant with ``D22 = 0`` (the caller removes it) and a full-order controller
``ẋ_K = A_K x_K + B_K y``, ``u = C_K x_K + D_K y``, the closed loop ``(𝒜, ℬ, 𝒞, 𝒟)`` and a
Lyapunov matrix ``𝒫 = [[X, U], [Uᵀ, ·]]`` with ``𝒫⁻¹ = [[Y, V], [Vᵀ, ·]]`` give, with
``Π = [[Y, I], [Vᵀ, 0]]`` (Scherer, Gahinet & Chilali, IEEE TAC 42(7), 1997, eqs. 32–36),

    Πᵀ𝒫Π    = [[Y, I], [I, X]]
    Πᵀ𝒫𝒜Π  = [[A Y + B2 Ĉ, A + B2 D̂ C2], [Â, X A + B̂ C2]]
    Πᵀ𝒫ℬ    = [[B1 + B2 D̂ D21], [X B1 + B̂ D21]]
    𝒞Π      = [C1 Y + D12 Ĉ, C1 + D12 D̂ C2],     𝒟 = D11 + D12 D̂ D21

linear in ``(X, Y, Â, B̂, Ĉ, D̂)`` (the paper's K, L, M, N), where

    Â = U A_K Vᵀ + U B_K C2 Y + X B2 C_K Vᵀ + X (A + B2 D_K C2) Y,
    B̂ = U B_K + X B2 D_K,   Ĉ = C_K Vᵀ + D_K C2 Y,   D̂ = D_K.

Every specification is an LMI in these variables by a congruence with ``Π`` of its
analysis LMI in ``𝒫`` — all with the *same* ``𝒫``, which is what makes the multiobjective
problem convex and its optimum an upper bound of the true one (conservative).

Analysis LMIs used (``≺ 0`` negative definite; continuous / discrete time):

* H∞ ``‖T‖∞ < γ`` (bounded-real lemma):
  ``[[𝒜ᵀ𝒫 + 𝒫𝒜, 𝒫ℬ, 𝒞ᵀ], [·, −γI, 𝒟ᵀ], [·, ·, −γI]] ≺ 0`` /
  ``[[𝒫, 𝒫𝒜, 𝒫ℬ, 0], [·, 𝒫, 0, 𝒞ᵀ], [·, ·, γI, 𝒟ᵀ], [·, ·, ·, γI]] ≻ 0``;
* H2 ``‖T‖₂² < trace Z`` (observability Gramian ``≺ 𝒫``):
  ``[[𝒜ᵀ𝒫 + 𝒫𝒜, 𝒞ᵀ], [𝒞, −I]] ≺ 0``, ``[[Z, ℬᵀ𝒫], [𝒫ℬ, 𝒫]] ≻ 0``, ``𝒟 = 0`` /
  ``[[𝒫, 𝒫𝒜, 0], [·, 𝒫, 𝒞ᵀ], [0, 𝒞, I]] ≻ 0``, ``[[𝒫, 𝒫ℬ, 0], [·, Z, 𝒟ᵀ], [0, 𝒟, I]] ≻ 0``;
* pole region ``(L, M)``: ``L ⊗ 𝒫 + M ⊗ 𝒜ᵀ𝒫 + Mᵀ ⊗ 𝒫𝒜 ≺ 0``
  (:mod:`lmi_gimc.synthesis.multiobjective.regions`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from ...systems import PlantBlocks
from .specs import ChannelBlocks

__all__ = ["SgcVariables", "FeedforwardVariables", "Lmi", "sgc_variables",
           "feedforward_variables", "hinf_lmis", "h2_lmis", "region_lmi", "coupling_lmi"]


@dataclass(frozen=True)
class SgcVariables:
    """The linearising variables: ``X, Y (n, n)`` symmetric, ``Â (n, n)``, ``B̂ (n, ny)``,
    ``Ĉ (nu, n)``, ``D̂ (nu, ny)``."""

    X: cp.Variable
    Y: cp.Variable
    Ah: cp.Variable
    Bh: cp.Variable
    Ch: cp.Variable
    Dh: cp.Variable

    names = ("X", "Y", "Ah", "Bh", "Ch", "Dh")

    def values(self) -> dict[str, np.ndarray]:
        """The solved values as arrays (after a solve)."""
        return {name: np.asarray(getattr(self, name).value, dtype=float) for name in self.names}

    def loop(self, b: PlantBlocks):
        """``(Πᵀ𝒫𝒜Π, Πᵀ𝒫Π)``, both ``(2n, 2n)`` affine expressions."""
        eye = np.eye(b.n)
        Abar = cp.bmat([[b.A @ self.Y + b.B2 @ self.Ch, b.A + b.B2 @ self.Dh @ b.C2],
                        [self.Ah, self.X @ b.A + self.Bh @ b.C2]])
        return Abar, cp.bmat([[self.Y, eye], [eye, self.X]])

    def channel(self, b: PlantBlocks, ch: ChannelBlocks):
        """``(Πᵀ𝒫ℬ (2n, nw_c), 𝒞Π (nz_c, 2n), 𝒟 (nz_c, nw_c))`` of one channel."""
        Bbar = cp.vstack([ch.B1 + b.B2 @ self.Dh @ ch.D21, self.X @ ch.B1 + self.Bh @ ch.D21])
        Cbar = cp.hstack([ch.C1 @ self.Y + ch.D12 @ self.Ch, ch.C1 + ch.D12 @ self.Dh @ b.C2])
        return Bbar, Cbar, ch.D11 + ch.D12 @ self.Dh @ ch.D21


@dataclass(frozen=True)
class FeedforwardVariables:
    """The variables ``Y (n, n)``, ``Ĉ (nu, n)``, ``D̂ (nu, ny)`` of a disturbance-feedforward
    plant: the ``Y`` rows and columns of every SGC LMI (a principal submatrix, hence
    necessary), which the observer-based controller of
    :func:`lmi_gimc.synthesis.multiobjective.recovery.feedforward_controller` meets exactly
    (``X → ∞`` in the full variables). Their closed loop is ``(A + B2 F, B1 + B2 D̂ D21,
    C1 + D12 F, D11 + D12 D̂ D21)`` with ``F = Ĉ Y⁻¹`` and Lyapunov matrix ``Y⁻¹``."""

    Y: cp.Variable
    Ch: cp.Variable
    Dh: cp.Variable

    names = ("Y", "Ch", "Dh")

    def values(self) -> dict[str, np.ndarray]:
        return {name: np.asarray(getattr(self, name).value, dtype=float) for name in self.names}

    def loop(self, b: PlantBlocks):
        """``(A Y + B2 Ĉ, Y)``, both ``(n, n)``."""
        return b.A @ self.Y + b.B2 @ self.Ch, self.Y

    def channel(self, b: PlantBlocks, ch: ChannelBlocks):
        return (ch.B1 + b.B2 @ self.Dh @ ch.D21, ch.C1 @ self.Y + ch.D12 @ self.Ch,
                ch.D11 + ch.D12 @ self.Dh @ ch.D21)


@dataclass(frozen=True)
class Lmi:
    """``sign · expr ≻ 0`` (``sign = -1``: ``expr ≺ 0``), ``expr`` a symmetric expression."""

    name: str
    expr: Any
    sign: int

    def constraint(self, margin: float = 0.0):
        """``sign · expr ⪰ margin · I``."""
        m = self.expr.shape[0]
        return self.sign * self.expr >> margin * np.eye(m)


def _sym(M):
    return (M + M.T) / 2


def sgc_variables(n: int, nu: int, ny: int) -> SgcVariables:
    return SgcVariables(cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True),
                        cp.Variable((n, n)), cp.Variable((n, ny)), cp.Variable((nu, n)),
                        cp.Variable((nu, ny)))


def feedforward_variables(n: int, nu: int, ny: int) -> FeedforwardVariables:
    return FeedforwardVariables(cp.Variable((n, n), symmetric=True), cp.Variable((nu, n)),
                                cp.Variable((nu, ny)))


def hinf_lmis(Abar, Pbar, Bbar, Cbar, Dbar, gamma, discrete: bool, name: str) -> list[Lmi]:
    """Bounded-real LMI of ``‖T‖∞ < γ`` (``gamma`` a number or a scalar expression).

    Discrete time: the LMI after the congruence ``E = [[I, −I], [0, I]] ⊕ I`` on its first
    two block rows, which leaves ``𝒫(𝒜 − I)`` where ``𝒫𝒜`` and ``𝒫`` nearly cancel
    (a fast-sampled plant, ``A ≈ I``).
    """
    m, p = Bbar.shape[1], Cbar.shape[0]
    N = Pbar.shape[0]
    Im, Ip = np.eye(m), np.eye(p)
    if not discrete:
        M = cp.bmat([[Abar + Abar.T, Bbar, Cbar.T],
                     [Bbar.T, -gamma * Im, Dbar.T],
                     [Cbar, Dbar, -gamma * Ip]])
        return [Lmi(name, _sym(M), -1)]
    W = Abar - Pbar
    M = cp.bmat([[Pbar, W, Bbar, np.zeros((N, p))],
                 [W.T, -(W + W.T), -Bbar, Cbar.T],
                 [Bbar.T, -Bbar.T, gamma * Im, Dbar.T],
                 [np.zeros((p, N)), Cbar, Dbar, gamma * Ip]])
    return [Lmi(name, _sym(M), +1)]


def h2_lmis(Abar, Pbar, Bbar, Cbar, Dbar, Z, discrete: bool, name: str) -> list[Lmi]:
    """Gramian LMIs of ``‖T‖₂² < trace Z`` (``Z (nw_c, nw_c)`` symmetric variable).

    In continuous time the caller also imposes ``𝒟 = 0``; in discrete time the Gramian LMI
    is taken after the same congruence as in :func:`hinf_lmis`.
    """
    p = Cbar.shape[0]
    N = Pbar.shape[0]
    if not discrete:
        gram = cp.bmat([[Abar + Abar.T, Cbar.T], [Cbar, -np.eye(p)]])
        bound = cp.bmat([[Z, Bbar.T], [Bbar, Pbar]])
        return [Lmi(f"{name} gramian", _sym(gram), -1), Lmi(f"{name} trace", _sym(bound), +1)]
    W = Abar - Pbar
    gram = cp.bmat([[Pbar, W, np.zeros((N, p))],
                    [W.T, -(W + W.T), Cbar.T],
                    [np.zeros((p, N)), Cbar, np.eye(p)]])
    bound = cp.bmat([[Pbar, Bbar, np.zeros((N, p))],
                     [Bbar.T, Z, Dbar.T],
                     [np.zeros((p, N)), Dbar, np.eye(p)]])
    return [Lmi(f"{name} gramian", _sym(gram), +1), Lmi(f"{name} trace", _sym(bound), +1)]


def region_lmi(Abar, Pbar, L: np.ndarray, M: np.ndarray, name: str) -> Lmi:
    """``L ⊗ Πᵀ𝒫Π + M ⊗ (Πᵀ𝒫𝒜Π)ᵀ + Mᵀ ⊗ Πᵀ𝒫𝒜Π ≺ 0``.

    A disk (``M = [[0, 1], [0, 0]]``, ``L = [[−r, −c], [−c, −r]]``) is taken after the
    congruence ``[[I, I], [0, I]]``: ``[[r𝒫, r𝒫 − Wᵀ], [r𝒫 − W, 2r𝒫 − W − Wᵀ]] ≻ 0`` with
    ``W = 𝒫(𝒜 − cI)``, which keeps the small ``r𝒫 − W`` of a disk close to the spectrum.
    """
    k = L.shape[0]
    if k == 2 and np.array_equal(M, np.array([[0.0, 1.0], [0.0, 0.0]])) and L[0, 0] == L[1, 1]:
        r, c = -L[0, 0], -L[0, 1]
        W = Abar - c * Pbar
        G = r * Pbar - W
        return Lmi(name, _sym(cp.bmat([[r * Pbar, G.T], [G, G + G.T]])), +1)
    rows = [[L[i, j] * Pbar + M[i, j] * Abar.T + M[j, i] * Abar for j in range(k)]
            for i in range(k)]
    return Lmi(name, _sym(cp.bmat(rows)), -1)


def coupling_lmi(v: SgcVariables, kappa) -> Lmi:
    """``[[Y, κI], [κI, X]] ⪰ 0``: ``eig(X Y) ≥ κ²``, i.e. ``I − X Y`` far from singular."""
    eye = np.eye(v.X.shape[0])
    return Lmi("coupling", _sym(cp.bmat([[v.Y, kappa * eye], [kappa * eye, v.X]])), +1)
