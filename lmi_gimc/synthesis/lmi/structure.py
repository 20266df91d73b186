"""Stage 1 of the LMI method: the plant balanced, its two projected LMIs and their limit
forms (the blocks that go to infinity eliminated; disturbance-feedforward and
output-estimation structure detected). :func:`design_plant` runs the stage."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ...systems import PlantBlocks, balance_io, balance_states
from .algebra import null_space, range_split

__all__ = ["Scaling", "LmiData", "Reduced", "Structure", "DesignPlant", "design_plant",
           "scale_plant", "lmi_level0", "reduce_lmi", "plant_structure"]


@dataclass(frozen=True)
class Scaling:
    t: np.ndarray   #: state scaling, x = diag(t) x̃
    su: np.ndarray  #: u = diag(su) ũ
    sy: np.ndarray  #: ỹ = diag(sy) y


def scale_plant(b: PlantBlocks, scale: bool) -> tuple[PlantBlocks, Scaling]:
    """Balance the plant (power-of-two diagonal scalings, :func:`balance_states` and
    :func:`balance_io`); see the module docstring."""
    if not scale:
        return b, Scaling(np.ones(b.n), np.ones(b.nu), np.ones(b.ny))
    b, t = balance_states(b)
    b, su, sy = balance_io(b)
    return b, Scaling(t, su, sy)


@dataclass
class LmiData:
    """An LMI ``Ψ_c + γ·Ψ_g + Σ_t c_t (K_tᵀ X N_t + N_tᵀ X K_t) ⪯ 0`` in a symmetric X.

    ``terms`` is a list of ``(K_t, N_t, c_t)`` with ``K_t, N_t`` of shape ``(r, m)``.
    """

    Psi_c: np.ndarray
    Psi_g: np.ndarray
    terms: list[tuple[np.ndarray, np.ndarray, float]]

    @property
    def m(self) -> int:
        return self.Psi_c.shape[0]

    def congruence(self, L: np.ndarray) -> LmiData:
        """The same LMI in the variable X̃ with X = L X̃ Lᵀ."""
        return LmiData(self.Psi_c, self.Psi_g, [(L.T @ K, L.T @ N, c)
                                                 for K, N, c in self.terms])

    def restrict(self, U: np.ndarray) -> LmiData:
        """X = U X_u Uᵀ (valid when the other blocks of X do not enter)."""
        return self.congruence(U)

    def project(self, W: np.ndarray) -> LmiData:
        return LmiData(W.T @ self.Psi_c @ W, W.T @ self.Psi_g @ W,
                        [(K @ W, N @ W, c) for K, N, c in self.terms])

    def coefficients(self, E: np.ndarray) -> np.ndarray:
        """Coefficient matrices of the basis matrices ``E`` (shape (nb, r, r))."""
        out = np.zeros((E.shape[0], self.m, self.m))
        for K, N, c in self.terms:
            T = K.T[None] @ E @ N[None]
            out += c * (T + T.transpose(0, 2, 1))
        return out

    def value(self, X: np.ndarray, gamma: float) -> np.ndarray:
        return self.Psi_c + gamma * self.Psi_g + self.coefficients(X[None])[0]


def lmi_level0(b: PlantBlocks, discrete: bool, which: str) -> tuple[LmiData, np.ndarray]:
    """The projected R-LMI (``which="R"``) or S-LMI (``"S"``) and its null-space basis.

    R: ``N12 = null [B2ᵀ D12ᵀ] = [N_x; N_z]``; with ``K = Aᵀ N_x + C1ᵀ N_z`` the projected
    ``(x, z)`` block is ``sym(Kᵀ R N_x) − γ N_zᵀ N_z`` in continuous time and
    ``Kᵀ R K − N_xᵀ R N_x − γ N_zᵀ N_z`` in discrete time. S is the dual (``A ↔ Aᵀ``,
    ``B1 ↔ C1ᵀ``, ``B2 ↔ C2ᵀ``, ``D12 ↔ D21ᵀ``, ``D11 ↔ D11ᵀ``).
    """
    n = b.n
    if which == "R":
        A, B1, C1, D11 = b.A, b.B1, b.C1, b.D11
        Nfull = null_space(np.hstack([b.B2.T, b.D12.T]))
    else:
        A, B1, C1, D11 = b.A.T, b.C1.T, b.B1.T, b.D11.T
        Nfull = null_space(np.hstack([b.C2, b.D21]))
    nz, nw = C1.shape[0], B1.shape[1]
    m1 = Nfull.shape[1]
    W = np.zeros((n + nz + nw, m1 + nw))
    W[:n + nz, :m1] = Nfull
    W[n + nz:, m1:] = np.eye(nw)
    M0 = np.zeros((n + nz + nw, n + nz + nw))
    M0[:n, n + nz:] = B1
    M0[n:n + nz, n + nz:] = D11
    M0 = M0 + M0.T
    Mg = np.zeros_like(M0)
    Mg[n:, n:] = -np.eye(nz + nw)
    Nx, Nz = Nfull[:n], Nfull[n:]
    K = np.hstack([A.T @ Nx + C1.T @ Nz, np.zeros((n, nw))])
    N = np.hstack([Nx, np.zeros((n, nw))])
    if discrete:
        terms = [(K, K, 0.5), (N, N, -0.5)]
    else:
        terms = [(K, N, 1.0)]
    return LmiData(W.T @ M0 @ W, W.T @ Mg @ W, terms), Nfull


@dataclass
class Reduced:
    """The limit form of one of the two LMIs after eliminating the blocks that go to ∞.

    The variable is ``X_u`` (``r × r``) with ``X = U X_u Uᵀ + (blocks → ∞)``;
    ``lmi`` is None when the whole variable went to infinity; ``extra`` are the
    variable-free LMIs (in γ only) the elimination lemma left behind.
    """

    U: np.ndarray
    lmi: LmiData | None
    extra: list[LmiData]
    levels: int
    infinite: bool = False  #: the whole variable tends to infinity (DF / OE structure)

    @property
    def r(self) -> int:
        return 0 if (self.lmi is None or self.infinite) else self.U.shape[1]


def reduce_lmi(lmi: LmiData, n: int, discrete: bool, rtol: float = 1e-9) -> Reduced:
    """Eliminate, level by level, the blocks of X that do not enter the LMI.

    Continuous time (one term ``sym(Kᵀ X N)``): with ``U`` spanning the range of ``N``
    and ``V`` its complement, ``X_vv`` does not enter (it goes to ∞ in the limit form),
    and the free ``X_vu`` enters as ``sym((VᵀK)ᵀ X_vu (UᵀN))``; the elimination lemma
    replaces it by the two projections onto ``null(VᵀK)`` (an LMI in ``X_uu`` of the same
    form, treated again) and onto ``null(UᵀN)`` (free of X). The recursion follows the
    infinite-zero structure of the singular problem (``D12 = 0`` with ``C1 B2 = 0`` …).
    Discrete time: X enters through ``Kᵀ X K`` and ``Nᵀ X N`` only; one level.
    """
    U = np.eye(n)
    extra: list[LmiData] = []
    levels = 0
    while True:
        r = U.shape[1]
        if r == 0:
            return Reduced(U, None, extra, levels)
        J = np.hstack([N for _, N, _ in lmi.terms] + ([K for K, _, _ in lmi.terms]
                                                      if discrete else []))
        Q, r1 = range_split(J, r, rtol)
        if r1 == r:
            return Reduced(U, lmi, extra, levels)
        levels += 1
        Uu, Vv = Q[:, :r1], Q[:, r1:]
        if discrete:
            return Reduced(U @ Uu, lmi.restrict(Uu), extra, levels)
        (K, N, c), = lmi.terms
        P = Vv.T @ K
        Nu = Uu.T @ N
        WQ = null_space(Nu)
        if WQ.shape[1]:
            extra.append(LmiData(WQ.T @ lmi.Psi_c @ WQ, WQ.T @ lmi.Psi_g @ WQ, []))
        WP = null_space(P)
        if WP.shape[1] == 0:
            return Reduced(U @ Uu, None, extra, levels)
        lmi = LmiData(WP.T @ lmi.Psi_c @ WP, WP.T @ lmi.Psi_g @ WP,
                       [(Uu.T @ K @ WP, Nu @ WP, c)])
        U = U @ Uu


@dataclass(frozen=True)
class Structure:
    """The two LMIs at level 0 (balanced coordinates) and their limit forms."""

    R0: LmiData
    S0: LmiData
    N12: np.ndarray
    N21: np.ndarray
    R: Reduced
    S: Reduced


def _feedforward(A, B, C, D, discrete: bool) -> bool:
    """D square, well conditioned and A − B D^{-1} C stable (DF / OE structure), with the
    stability margin of :func:`_stable_split` (a slow weight pole at −2.5e-6 beside a
    fast one at −1e4 is stable, which a margin relative to the spectral radius denied)."""
    if D.shape[0] != D.shape[1] or D.size == 0 or np.linalg.cond(D) > 1e8:
        return False
    return _stable_split(A - B @ np.linalg.solve(D, C), discrete).shape[1] == 0


def _stable_split(A: np.ndarray, discrete: bool) -> np.ndarray:
    """Orthonormal basis of the invariant subspace of the modes of A that are not clearly
    stable (ordered real Schur form; the other modes have Re λ < −1e-12·max(1, ‖A‖) or
    |λ| < 1 − 1e-12)."""
    scale = max(1.0, float(np.linalg.norm(A, 1)))
    if discrete:
        def keep(re, im):
            return np.hypot(re, im) >= 1 - 1e-12
    else:
        def keep(re, im):
            return re >= -1e-12 * scale
    _, Z, k = sla.schur(A, output="real", sort=keep)
    return Z[:, :k].copy()


def _partial_feedforward(A, B1, C1, C2, D11, D21, discrete: bool) -> Reduced | None:
    """Limit form of the S-LMI when D21 is square and invertible (dually the R-LMI).

    With ``Ã = A − B1 D21⁻¹ C2`` the projected S-LMI is
    ``[[sym(S Ã) − γ C̄ᵀC̄, C̃ᵀ], [C̃, −γI]] ⪯ 0`` (continuous; ``ÃᵀSÃ − S`` in discrete
    time), ``C̄ = D21⁻¹C2``, ``C̃ = C1 − D11 D21⁻¹ C2``. On the stable invariant subspace of
    Ã, S goes to infinity in the limit; what remains is the same LMI on the other modes,
    ``S_u = Uᵀ S U`` with U an orthonormal basis of their invariant subspace.
    """
    n = A.shape[0]
    if D21.shape[0] != D21.shape[1] or D21.size == 0 or np.linalg.cond(D21) > 1e8:
        return None
    Cb = np.linalg.solve(D21, C2)
    At = A - B1 @ Cb
    U = _stable_split(At, discrete)
    k = U.shape[1]
    if k == n:
        return None
    if k == 0:
        return Reduced(np.zeros((n, 0)), None, [], 0, infinite=True)
    nz = C1.shape[0]
    Au = U.T @ At @ U
    Cbu = Cb @ U
    Ctu = (C1 - D11 @ Cb) @ U
    m = k + nz
    Psi_c = np.zeros((m, m))
    Psi_c[k:, :k] = Ctu
    Psi_c[:k, k:] = Ctu.T
    Psi_g = np.zeros((m, m))
    Psi_g[:k, :k] = -Cbu.T @ Cbu
    Psi_g[k:, k:] = -np.eye(nz)
    K = np.hstack([Au, np.zeros((k, nz))])
    N = np.hstack([np.eye(k), np.zeros((k, nz))])
    terms = [(K, K, 0.5), (N, N, -0.5)] if discrete else [(K, N, 1.0)]
    return Reduced(U, LmiData(Psi_c, Psi_g, terms), [], 0)


def plant_structure(b: PlantBlocks, discrete: bool) -> Structure:
    n = b.n
    R0, N12 = lmi_level0(b, discrete, "R")
    S0, N21 = lmi_level0(b, discrete, "S")
    Rr = reduce_lmi(R0, n, discrete)
    Sr = reduce_lmi(S0, n, discrete)
    # Disturbance feedforward (D21 invertible, A − B1 D21⁻¹ C2 stable): with
    # N21 ∝ [I; −D21⁻¹C2] the projected S-LMI is a Lyapunov inequality for the stable
    # A − B1 D21⁻¹ C2 bordered by a −γI block, so S = αS_d (S_d ≻ 0 a Lyapunov solution)
    # satisfies it for every γ > 0 once α is large, and S⁻¹ → 0 removes S from the
    # coupling (Finsler's lemma): the limit form keeps the R-LMI and R_uu ⪰ 0 only.
    # Output estimation (D12 invertible, A − B2 D12⁻¹ C1 stable) is the dual case.
    if _feedforward(b.A, b.B1, b.C2, b.D21, discrete):
        Sr = Reduced(np.zeros((n, 0)), None, [], Sr.levels, infinite=True)
    elif _feedforward(b.A.T, b.C1.T, b.B2.T, b.D12.T, discrete):
        Rr = Reduced(np.zeros((n, 0)), None, [], Rr.levels, infinite=True)
    if not Sr.infinite:
        red = _partial_feedforward(b.A, b.B1, b.C1, b.C2, b.D11, b.D21, discrete)
        if red is not None and not red.infinite:
            Sr = red
    if not Rr.infinite:
        red = _partial_feedforward(b.A.T, b.C1.T, b.B1.T, b.B2.T, b.D11.T, b.D12.T, discrete)
        if red is not None and not red.infinite:
            Rr = red
    return Structure(R0, S0, N12, N21, Rr, Sr)


@dataclass(frozen=True)
class DesignPlant:
    """The plant the LMIs are built on: balanced (``scaling``), with ``D22 = 0``
    (``D22`` keeps the scaled original), and its :class:`Structure`."""

    b: PlantBlocks
    scaling: Scaling
    D22: np.ndarray
    structure: Structure


def design_plant(b0: PlantBlocks, scale: bool, discrete: bool) -> DesignPlant:
    """Balance ``b0`` (if ``scale``), set ``D22 = 0`` and find the LMIs' structure."""
    b, sc = scale_plant(b0, scale)
    D22s = b.D22
    b = PlantBlocks(b.A, b.B1, b.B2, b.C1, b.C2, b.D11, b.D12, b.D21,
                    np.zeros_like(b.D22), b.dt)
    return DesignPlant(b, sc, D22s, plant_structure(b, discrete))
