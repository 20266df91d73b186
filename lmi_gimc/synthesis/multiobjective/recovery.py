"""Controller recovery from the linearising variables of the SGC change of variables.

Given ``X, Y, Â, B̂, Ĉ, D̂`` (:mod:`lmi_gimc.synthesis.multiobjective.sgc`), any
factorisation ``U Vᵀ = I − X Y`` with invertible ``U, V`` gives the controller

    D_K = D̂,   C_K = (Ĉ − D_K C2 Y) V⁻ᵀ,   B_K = U⁻¹ (B̂ − X B2 D_K),
    A_K = U⁻¹ (Â − X (A + B2 D_K C2) Y − U B_K C2 Y − X B2 C_K Vᵀ) V⁻ᵀ.

``I − X Y`` is invertible because ``[[Y, I], [I, X]] ≻ 0``; the factorisation is the
balanced one from its singular value decomposition, ``I − X Y = W Σ Rᵀ``,
``U = W Σ^½``, ``V = R Σ^½``, whose inverses cost one division by ``Σ^½`` each.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import SolverError
from ...systems import PlantBlocks

__all__ = ["ControllerMatrices", "recover_controller", "feedforward_controller", "with_d22",
           "project_feedthrough", "is_feedforward"]


@dataclass(frozen=True)
class ControllerMatrices:
    """``u = K y`` with ``ẋ_K = AK x_K + BK y``, ``u = CK x_K + DK y``; ``cond_factor`` is
    the condition number of ``I − X Y`` (the cost of the recovery in accuracy)."""

    AK: np.ndarray
    BK: np.ndarray
    CK: np.ndarray
    DK: np.ndarray
    cond_factor: float


def recover_controller(b: PlantBlocks, values: dict[str, np.ndarray]) -> ControllerMatrices:
    """The full-order controller of the SGC variables ``values`` for the plant ``b``.

    ``b`` must be the plant the variables were solved for (``D22`` ignored: the controller
    is that of ``D22 = 0``, see :func:`with_d22`). Raises :class:`SolverError` if
    ``I − X Y`` is numerically singular.
    """
    X, Y = values["X"], values["Y"]
    Ah, Bh, Ch, Dh = values["Ah"], values["Bh"], values["Ch"], values["Dh"]
    n = b.n
    W, sig, Rt = np.linalg.svd(np.eye(n) - X @ Y)
    if sig.size and (sig[-1] <= 1e-14 * sig[0] or sig[-1] == 0):
        raise SolverError("controller recovery: I - X Y is singular (the LMI solution sits on "
                          "the boundary of [[Y, I], [I, X]] > 0)", status="singular_coupling",
                          hint="a larger backoff")
    root = np.sqrt(sig)
    U, V = W * root[None, :], Rt.T * root[None, :]
    Uinv = (W / root[None, :]).T           # Σ^-½ Wᵀ
    VinvT = Rt.T / root[None, :]           # R Σ^-½
    DK = Dh
    CK = (Ch - DK @ b.C2 @ Y) @ VinvT
    BK = Uinv @ (Bh - X @ b.B2 @ DK)
    inner = Ah - X @ (b.A + b.B2 @ DK @ b.C2) @ Y - U @ BK @ b.C2 @ Y - X @ b.B2 @ CK @ V.T
    AK = Uinv @ inner @ VinvT
    cond = float(sig[0] / sig[-1]) if sig.size else 1.0
    return ControllerMatrices(AK, BK, CK, DK, cond)


def is_feedforward(b: PlantBlocks) -> np.ndarray | None:
    """Eigenvalues of ``A − B1 D21⁻¹ C2`` when ``D21`` is square and well conditioned
    (disturbance feedforward: ``w`` is recovered from ``y`` and the state), else None."""
    if b.D21.shape[0] != b.D21.shape[1] or np.linalg.cond(b.D21) > 1e8:
        return None
    return np.linalg.eigvals(b.A - b.B1 @ np.linalg.solve(b.D21, b.C2))


def feedforward_controller(b: PlantBlocks, values: dict[str, np.ndarray]) -> ControllerMatrices:
    """Observer-based controller of a disturbance-feedforward plant (``D22 = 0``).

    With ``F = Ĉ Y⁻¹``: ``x̂' = A x̂ + B2 u + B1 D21⁻¹ (y − C2 x̂)`` reconstructs the state
    (error dynamics ``A − B1 D21⁻¹ C2``, not excited by ``w``) and
    ``u = (F − D̂ C2) x̂ + D̂ y`` applies ``u = F x + D̂ D21 w``; so
    ``A_K = A − L C2 + B2 (F − D̂ C2)``, ``B_K = L + B2 D̂``, ``C_K = F − D̂ C2``,
    ``D_K = D̂`` with ``L = B1 D21⁻¹``. ``cond_factor`` reports ``cond(Y)``.
    """
    Y, Ch, Dh = values["Y"], values["Ch"], values["Dh"]
    F = np.linalg.solve(Y, Ch.T).T
    L = np.linalg.solve(b.D21.T, b.B1.T).T
    CK = F - Dh @ b.C2
    AK = b.A - L @ b.C2 + b.B2 @ CK
    return ControllerMatrices(AK, L + b.B2 @ Dh, CK, Dh, float(np.linalg.cond(Y)))


def with_d22(K: ControllerMatrices, D22: np.ndarray) -> ControllerMatrices:
    """The controller of a plant with feedthrough ``D22`` from that of ``D22 = 0``.

    With ``ỹ = y − D22 u`` the loop ``u = K̃ ỹ`` is ``u = (I + K̃ D22)⁻¹ K̃ y``; in state
    space, with ``E = (I + D_K D22)⁻¹``: ``A_K − B_K D22 E C_K``, ``B_K (I − D22 E D_K)``,
    ``E C_K``, ``E D_K``. Raises :class:`SolverError` if ``I + D_K D22`` is singular.
    """
    if not np.any(D22):
        return K
    nu = K.DK.shape[0]
    M = np.eye(nu) + K.DK @ D22
    if np.linalg.cond(M) > 1e12:
        raise SolverError("ill-posed loop: I + D_K D22 is singular for the recovered "
                          "controller", status="ill_posed", hint="a larger backoff")
    E = np.linalg.inv(M)
    return ControllerMatrices(K.AK - K.BK @ D22 @ E @ K.CK,
                              K.BK @ (np.eye(D22.shape[0]) - D22 @ E @ K.DK),
                              E @ K.CK, E @ K.DK, K.cond_factor)


def project_feedthrough(Dh: np.ndarray, pairs: list[tuple[np.ndarray, np.ndarray]]
                        ) -> np.ndarray:
    """Nearest ``D̂`` (Frobenius) with ``D12 D̂ D21 = 0`` for every pair ``(D12, D21)``.

    The LMI solver meets these equalities only to its tolerance; a continuous-time H2
    channel needs them exactly (a feedthrough of 1e-9 makes its H2 norm infinite). The
    orthogonal projection of ``vec D̂`` onto the null space of the stacked
    ``D21ᵀ ⊗ D12``.
    """
    if not pairs:
        return Dh
    rows = np.vstack([np.kron(D21.T, D12) for D12, D21 in pairs])
    _, s, Vt = np.linalg.svd(rows)
    rank = int(np.sum(s > 1e-12 * max(1.0, s[0] if s.size else 0.0)))
    if rank == 0:
        return Dh
    R = Vt[:rank]
    x = Dh.reshape(-1, order="F")
    return (x - R.T @ (R @ x)).reshape(Dh.shape, order="F")
