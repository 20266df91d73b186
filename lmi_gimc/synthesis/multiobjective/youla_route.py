"""The Youla route: the controller over a basis, one bounded-real LMI per channel.

For a stable generalized plant with ``P22 = 0`` and one control and one measurement (the
GIMC Q-design plant is one), every closed loop is affine in the controller,
``lft(P, K) = P11 + P12 K P21``, and with ``K = Σ_k θ_k φ_k`` over a stable basis
(:mod:`lmi_gimc.bases`, ``φ_0 = 1``) the channel ``w[w] → z[z]`` is

    T(θ) = P11 + Σ_k θ_k φ_k · (P12 P21)          (K is scalar: it commutes)

realised with ``θ`` in its output matrices only: the states of ``P11``, of ``P12 P21``
and one basis chain per output row of ``P12 P21``, driven by that row. The fixed part
(the input-to-"all pieces" system) is reduced to a minimal realisation (balanced
truncation, :func:`lmi_gimc.synthesis.youla.minimal_realization`, whose H∞ error bound is
reported). The bounded-real lemma of each H∞ channel, with a Lyapunov matrix of its own,
is then an LMI in ``(X_c, θ, γ)``; an H2 channel's norm is ``‖C(θ) Wc^{1/2}‖_F`` with the
Gramian ``Wc`` of its fixed ``(A, B)``, a second-order cone in θ, with ``D(θ) = 0``
(Hindi, Hassibi & Boyd, "Multiobjective H2/H∞-optimal
control via finite dimensional Q-parametrization and linear matrix inequalities",
Proc. ACC 1998). The optimum over the basis is exact (no common Lyapunov matrix); it
bounds the optimum over all controllers from above only through the restriction of K
to the span of the basis. The closed-loop poles are those of P and of the basis.

:func:`towards_zero` moves a verified design of either Youla program whose constraints
hold only to the verifier's tolerance towards ``θ = 0`` until they hold to rounding.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from ...bases import Basis
from ...errors import LmiGimcError, OptionError
from ...systems import PlantBlocks, is_stable, ss_matrices, statespace
from ..conic import solve_cvxpy
from ..youla import minimal_realization
from .regions import region_violation
from .specs import H2, ChannelBlocks
from .verification import EXACT_RTOL

__all__ = ["ChannelRealization", "check_plant", "channel_realization", "solve_youla",
           "constraint_excess", "towards_zero", "MOVE_WARN_RTOL",
           "YoulaSolution", "MINIMAL_RTOL", "NOTE"]

NOTE = ("K = sum of theta_k phi_k over the basis, one Lyapunov matrix per channel "
        "(Hindi-Hassibi-Boyd): exact over the basis, an upper bound on the optimum over "
        "all controllers through the basis only")

#: Hankel singular values kept by the minimal realisation of a channel's fixed part,
#: relative to the largest
MINIMAL_RTOL = 1e-9


def check_basis(basis, region, dt: float) -> None:
    """Raise OptionError unless ``basis`` is a :class:`Basis` whose poles (the poles the
    Youla routes add to the loop) lie in ``region`` (None: no region)."""
    if not isinstance(basis, Basis):
        raise OptionError(f"basis: method='youla' needs a lmi_gimc.bases.Basis (e.g. "
                          f"Laguerre(50, 20)), got {type(basis).__name__}")
    if region is not None and np.any(region_violation(region, basis.poles, dt) > 0):
        raise OptionError(f"region: basis poles outside {region.describe(dt)} (the "
                          "controller's poles include the basis poles)")


def check_plant(b: PlantBlocks, basis) -> None:
    """Raise OptionError unless the route applies: continuous time, ``nu = ny = 1``, a
    stable ``P`` with ``P22 = 0`` and a continuous-time :class:`Basis`."""
    check_basis(basis, None, 0)
    if b.dt or not basis.continuous:
        raise OptionError("method='youla': continuous-time plants and bases only")
    if b.nu != 1 or b.ny != 1:
        raise OptionError(f"method='youla' needs one control and one measurement (the "
                          f"controller commutes with the plant's maps), got nu={b.nu}, "
                          f"ny={b.ny}")
    P = statespace(b.A, np.hstack([b.B1, b.B2]), np.vstack([b.C1, b.C2]),
                   np.block([[b.D11, b.D12], [b.D21, b.D22]]), 0)
    if not is_stable(P):
        raise OptionError("method='youla' needs a stable generalized plant")
    markov = [b.D22] + [b.C2 @ np.linalg.matrix_power(b.A, k) @ b.B2 for k in range(b.n)]
    scale = max(1.0, float(np.max(np.abs(b.C2)) * np.max(np.abs(b.B2)) if b.n else 1.0))
    if max(float(np.max(np.abs(m))) for m in markov) > 1e-12 * scale:
        raise OptionError("method='youla' needs P22 = 0 (the measurement must not depend "
                          "on the control, as in the GIMC Q-design plant)")


@dataclass(frozen=True)
class ChannelRealization:
    """``T(θ) = (A, B, C0 + Σ_k θ_k Ck[k], D0 + Σ_k θ_k Dk[k])`` of one channel.

    Shapes: ``A (n, n)``, ``B (n, nw)``, ``C0 (nz, n)``, ``Ck (N+1, nz, n)``,
    ``D0 (nz, nw)``, ``Dk (N+1, nz, nw)``; ``error_bound`` is the H∞ error bound of the
    minimal realisation of the fixed part (per unit of ``max(1, |θ|₁)``).
    """

    A: np.ndarray
    B: np.ndarray
    C0: np.ndarray
    Ck: np.ndarray
    D0: np.ndarray
    Dk: np.ndarray
    error_bound: float


def _fixed_part(b: PlantBlocks, ch: ChannelBlocks, basis: Basis):
    """``w → [P11 w; M w; φ-chains of each row of M w]``, ``M = P12 P21``."""
    Af, Bf, _, _ = basis.statespace()
    n, N, nz, nw = b.n, Af.shape[0], ch.C1.shape[0], ch.B1.shape[1]
    # states: [x11 (P11); x21 (P21); x12 (P12 driven by P21's output); chains]
    size = 3 * n + nz * N
    A = np.zeros((size, size))
    B = np.zeros((size, nw))
    i11, i21, i12 = slice(0, n), slice(n, 2 * n), slice(2 * n, 3 * n)
    A[i11, i11] = A[i21, i21] = A[i12, i12] = b.A
    B[i11], B[i21] = ch.B1, ch.B1
    A[i12, i21] = b.B2 @ b.C2
    B[i12] = b.B2 @ ch.D21
    # M w = C1 x12 + D12 (C2 x21 + D21 w)
    Cm = np.zeros((nz, size))
    Cm[:, i12] = ch.C1
    Cm[:, i21] = ch.D12 @ b.C2
    Dm = ch.D12 @ ch.D21
    C = np.zeros((nz * (2 + N), size))
    D = np.zeros((nz * (2 + N), nw))
    C[:nz, i11], D[:nz] = ch.C1, ch.D11
    C[nz:2 * nz], D[nz:2 * nz] = Cm, Dm
    for r in range(nz):
        s = slice(3 * n + r * N, 3 * n + (r + 1) * N)
        A[s, s] = Af
        A[s] += Bf @ Cm[[r]]
        B[s] = Bf @ Dm[[r]]
        C[2 * nz + r * N:2 * nz + (r + 1) * N, s] = np.eye(N)
    return statespace(A, B, C, D, 0)


def channel_realization(b: PlantBlocks, ch: ChannelBlocks, basis: Basis,
                        rtol: float = MINIMAL_RTOL) -> ChannelRealization:
    """The channel's closed loop as a function of the basis coefficients θ."""
    H, err = minimal_realization(_fixed_part(b, ch, basis), rtol, return_bound=True)
    A, B, C, D = ss_matrices(H)
    nz, N = ch.C1.shape[0], basis.n_states
    C0, D0 = C[:nz], D[:nz]
    Ck = np.stack([C[nz:2 * nz]] + [C[2 * nz + np.arange(nz) * N + k] for k in range(N)])
    Dk = np.stack([D[nz:2 * nz]] + [D[2 * nz + np.arange(nz) * N + k] for k in range(N)])
    return ChannelRealization(A, B, C0, Ck, D0, Dk, float(err))


def _bounded_real(r: ChannelRealization, theta, level):
    """``[[AᵀX + XA, XB, Cᵀ], [BᵀX, −γI, Dᵀ], [C, D, −γI]] ⪯ 0`` with ``X ⪰ 0``."""
    n, nw, nz = r.A.shape[0], r.B.shape[1], r.C0.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    C = r.C0 + sum(theta[k] * r.Ck[k] for k in range(r.Ck.shape[0]))
    D = r.D0 + sum(theta[k] * r.Dk[k] for k in range(r.Dk.shape[0]))
    M = cp.bmat([[r.A.T @ X + X @ r.A, X @ r.B, C.T],
                 [r.B.T @ X, -level * np.eye(nw), D.T],
                 [C, D, -level * np.eye(nz)]])
    return [(M + M.T) / 2 << 0, X >> 0]


def _h2_bound(r: ChannelRealization, theta, level):
    """``‖T(θ)‖₂ ≤ level``: the feedthrough vanishes (``D(θ) = 0``, else the norm is
    infinite) and ``‖C(θ) Wc^{1/2}‖_F ≤ level`` with the controllability Gramian ``Wc`` of
    the fixed ``(A, B)`` — exact, a second-order cone in θ."""
    Wc = sla.solve_continuous_lyapunov(r.A, -r.B @ r.B.T)
    w, V = np.linalg.eigh(0.5 * (Wc + Wc.T))
    R = V * np.sqrt(np.clip(w, 0.0, None))
    C = r.C0 @ R + sum(theta[k] * (r.Ck[k] @ R) for k in range(r.Ck.shape[0]))
    D = r.D0 + sum(theta[k] * r.Dk[k] for k in range(r.Dk.shape[0]))
    cons = [cp.norm(cp.vec(C, order="F"), 2) <= level]
    if np.any(r.D0) or np.any(r.Dk):
        cons.append(D == 0)
    return cons


def _feedthrough_free(theta: np.ndarray, reals: list[ChannelRealization]) -> np.ndarray:
    """``θ`` projected onto ``D(θ) = 0`` of the H2 channels ``reals`` (the solver meets the
    equality only to its tolerance, and the H2 norm is infinite off it)."""
    rows = [(r.D0.ravel(), r.Dk.reshape(r.Dk.shape[0], -1).T) for r in reals
            if np.any(r.D0) or np.any(r.Dk)]
    if not rows:
        return theta
    d0 = np.concatenate([d for d, _ in rows])
    Dm = np.vstack([m for _, m in rows])
    return theta - np.linalg.pinv(Dm) @ (d0 + Dm @ theta)


@dataclass(frozen=True)
class YoulaSolution:
    """The basis coefficients ``theta (N+1,)``, the objective level and solver figures."""

    theta: np.ndarray
    level: float
    stats: dict
    states: tuple[int, ...]
    error_bounds: tuple[float, ...]


def solve_youla(b: PlantBlocks, chans: list[ChannelBlocks], bounds: list, basis: Basis,
                solver: str, options: dict,
                reals: list[ChannelRealization] | None = None) -> YoulaSolution:
    """Minimise the H∞ or H2 norm of ``chans[0]`` subject to ``‖T_c‖ ≤ bounds[c]``
    (c ≥ 1; H∞ by the bounded-real LMI, H2 by the Gramian cone of :func:`_h2_bound`).
    ``reals``: the channels' :func:`channel_realization`, when the caller has them.

    Raises InfeasibleError / SolverError from the solver.
    """
    theta = cp.Variable(basis.n_functions)
    gamma = cp.Variable()
    if reals is None:
        reals = [channel_realization(b, ch, basis) for ch in chans]
    cons = []
    for ch, r, level in zip(chans, reals, [gamma] + list(bounds), strict=True):
        cons += (_h2_bound(r, theta, level) if isinstance(ch.spec, H2)
                 else _bounded_real(r, theta, level))
    problem = cp.Problem(cp.Minimize(gamma), cons)
    stats = solve_cvxpy(problem, solver, options, "multiobjective (youla)")
    theta_v = _feedthrough_free(np.asarray(theta.value, dtype=float), [
        r for ch, r in zip(chans, reals, strict=True) if isinstance(ch.spec, H2)])
    return YoulaSolution(theta_v, float(gamma.value), stats,
                         tuple(r.A.shape[0] for r in reals),
                         tuple(r.error_bound for r in reals))


def constraint_excess(out) -> float:
    """Largest relative excess of a constraint's exact norm over its bound (0 if none)
    of a :class:`~.result.MultiobjectiveDesign`."""
    return max([c.norm / c.bound - 1.0 for c in out.constraints if c.bound > 0] + [0.0])


def towards_zero(out, scaled, theta: np.ndarray):
    """``out`` (verified, its constraints within :data:`NORM_RTOL`) moved along its
    coefficients ``theta`` towards ``θ = 0`` until every constraint holds to
    :data:`EXACT_RTOL`.

    ``θ = 0`` is ``K = 0`` on the bounded-real program (the route's plant is stable) and
    the parametrisation's central controller on the grid program. ``scaled(α)`` is the
    verified design of ``α·θ``; the closed loops are affine in θ and the feasible set is
    convex, so a factor ``α = 1 − 10^k·excess`` (k = 1, 2, …, down to 0.5) usually
    suffices. The first α whose design verifies with every constraint within 1e-9 is
    taken (a RuntimeWarning when it raises the objective's exact norm by more than
    :data:`MOVE_WARN_RTOL`); ``out`` itself when none does. ``info["shrink"]`` always
    records the excess, the factor (1: not moved) and, when moved, the objective before
    and after; ``"reason"`` when no factor serves.
    """
    excess = constraint_excess(out)
    record: dict = {"excess": excess, "factor": 1.0}
    if excess > EXACT_RTOL and not np.any(theta):
        record["reason"] = "θ = 0: nothing to move"
    elif excess > EXACT_RTOL:
        moved = _first_exact(scaled, excess, record)
        if moved is not None:
            record.update(factor=moved[0], objective_before=out.objective.norm,
                          objective_after=moved[1].objective.norm)
            _warn_cost(record)
            out = moved[1]
    for info in (out.info, out.design.info if out.design is not None else {}):
        info["shrink"] = dict(record)
    return out


#: relative rise of the objective above which a move towards θ = 0 warns
MOVE_WARN_RTOL = 1e-3


def _first_exact(scaled, excess: float, record: dict):
    """``(α, design)`` of the first factor whose design verifies with every constraint
    within :data:`EXACT_RTOL` (a candidate that cannot be built counts as failing), or
    None (``record["reason"]`` says why)."""
    for k in range(1, 10):
        alpha = max(1.0 - 10.0 ** k * excess, 0.5)
        try:
            cand = scaled(alpha)
        except (LmiGimcError, np.linalg.LinAlgError):
            cand = None
        if cand is not None and cand.verified and constraint_excess(cand) <= EXACT_RTOL:
            return alpha, cand
        if alpha <= 0.5:
            break
    record["reason"] = f"no factor down to 0.5 meets every constraint to {EXACT_RTOL:g}"
    return None


def _warn_cost(record: dict) -> None:
    before, after = record["objective_before"], record["objective_after"]
    if before > 0 and after > before * (1 + MOVE_WARN_RTOL):
        warnings.warn(
            f"lmi_gimc: the Youla design met its constraints only to the solver's "
            f"tolerance (excess {record['excess']:.2g}); moved towards θ = 0 by the factor "
            f"{record['factor']:.6g} so that they hold to {EXACT_RTOL:g}, the objective "
            f"rose from {before:.6g} to {after:.6g} (see info['shrink'])",
            RuntimeWarning, stacklevel=5)
