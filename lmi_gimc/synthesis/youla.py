"""Youla-parameter H∞ design on a frequency grid: Q from a stable basis by an SOCP.

Parametrisation
---------------
For a **stable** generalized plant ``P`` the controller ``K = 0`` stabilises, and every
stabilising controller of ``P`` (positive feedback ``u = K y``, closed loop
``lft(P, K) = P11 + P12 K (I − P22 K)^{-1} P21``) is

    K = Qy (I + P22 Qy)^{-1},        Qy := K (I − P22 K)^{-1},   Qy stable,

and the closed loop is affine in the Youla parameter: ``lft(P, K) = P11 + P12 Qy P21``.
With ``Qy = Σ_k Θ_k φ_k`` over a stable basis (:mod:`lmi_gimc.bases`, ``Θ_k`` real
``nu × ny`` matrices), each closed-loop frequency response is affine in ``θ = vec(Θ)``.

For the GIMC plant (:func:`lmi_gimc.gimc_plant`) ``P22 = 0``, so ``K = Qy`` and the GIMC
parameter is ``Q = −K`` (:func:`lmi_gimc.q_from_controller`). The issue's phrase
"controller = Q" holds there; in general ``Design.controller`` is ``K`` (what
``Design.from_controller`` verifies) and the Youla parameter ``Qy`` is in
``design.certificate["Q"]``.

Program
-------
On a grid ``ω_1 … ω_F`` (plus ``ω = 0`` and ``ω = ∞``, or the Nyquist frequency in
discrete time)::

    minimise β  subject to  σ̄(H0(jω_i) + Σ_k θ_k H_k(jω_i)) ≤ β   for every i
                            + the optional specifications (linear / conic in θ)

When ``nz = 1`` or ``nw = 1`` σ̄ is a Euclidean norm and all frequencies form one batched
second-order cone constraint built from stacked arrays; otherwise each frequency gives a
linear matrix inequality ``[[βI, H], [Hᴴ, βI]] ⪰ 0`` in its real embedding (size
``2(nz + nw)``), all frequencies in one batched cvxpy PSD constraint.

The optimum β is the **grid bound**: a lower bound of the best exact H∞ norm achievable
with this basis (a maximum over finitely many frequencies), never an H∞ norm itself. The
grid is refined until the exact norm of the delivered closed loop,
:func:`lmi_gimc.hinf_norm`, is within ``tol`` (relative) of the grid bound: each
iteration adds the exact peak frequency, its neighbours and the local maxima of σ̄ that
exceed the bound. (The exact norm is cross-checked against σ̄ on a dense grid of 1000 to
3000 frequencies, and the larger value drives the refinement, so that a peak missed by the
norm computation still gets onto the grid.) The reported ``design.gamma`` is always the
exact norm of the verified closed loop (:meth:`Design.from_controller`); should it fall
below the dense-grid value, a ``RuntimeWarning`` says so and ``info["dense_grid_max"]``
holds that value.

Numerics
--------
The variable is preconditioned, ``θ = T x`` with ``T`` from the Gram matrix of the stacked
closed-loop responses (see :func:`_preconditioner`); without it Clarabel stops on numerical
errors for large bases. If Clarabel still fails, it is retried with safer settings
(``info["solver_retries"]``); if a refined grid cannot be solved, the design of the
previous grid is delivered with a warning.

Specifications (all optional, each linear or conic in θ)
--------------------------------------------------------
:class:`StepEnvelope` (step response of a closed-loop channel, or of any affine
:class:`Channel` ``T0 + T1 Qy T2``, between bounds on a time grid), :class:`PeakControl`
(``|u(t)|`` for a step in ``w``), :class:`DCGain` / :class:`IntegralAction` (equality on
``Qy(0)``), :class:`HighFrequencyGain` (``σ̄(Qy(jω)) ≤ bound`` above a frequency). Time
responses are exact (matrix exponential of the basis-filtered channel, computed once).
If the program is infeasible, each specification is tried alone and then each left out,
and :class:`InfeasibleError` names the culprits (``details["infeasible_specs"]``).

Not implemented: a parametrisation around an observer-based controller for unstable
plants (an unstable ``P`` raises ``LinearSystemError``, use ``method="lmi"``).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import control as ct
import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from ..bases import Basis, DiscreteLaguerre, Laguerre, step_response_ss
from ..errors import InfeasibleError, ProblemError, SolverError, SystemError_
from ..systems import (
    as_statespace,
    frequency_response,
    is_continuous,
    is_stable,
    partition,
    statespace,
)
from .lmi import _svec_index, clarabel_settings, clarabel_status
from .result import Design, verify_controller

__all__ = [
    "hinfsyn_youla",
    "Channel",
    "StepEnvelope",
    "PeakControl",
    "DCGain",
    "IntegralAction",
    "HighFrequencyGain",
    "default_grid",
    "closed_loop_responses",
    "minimal_realization",
    "DEFAULT_ORDER",
    "DEFAULT_GRID_POINTS",
]

#: Laguerre order of the default basis.
DEFAULT_ORDER = 20
#: Number of logarithmically spaced points of the default grid.
DEFAULT_GRID_POINTS = 400
#: Solver statuses accepted as a solution (the result is verified exactly anyway).
_ACCEPTED = ("optimal", "optimal_inaccurate")
_INFEASIBLE = ("infeasible", "infeasible_inaccurate")


# ---------------------------------------------------------------------------------------
# specifications
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Channel:
    """A scalar closed-loop map ``T0 + T1 Qy T2``, affine in the Youla parameter.

    Parameters
    ----------
    T0 : 1×1 system (or scalar)
    T1 : 1×nu system (or array): left factor, e.g. a row of ``P12``.
    T2 : ny×1 system (or array): right factor, e.g. a column of ``P21``.

    Example (GIMC, open form, nominal inner disturbance response ``1 − G_N Q`` with
    ``Q = −Qy``): ``Channel(T0=1, T1=G_N, T2=1)``.
    """

    T0: Any
    T1: Any
    T2: Any

    @classmethod
    def from_plant(cls, P, nmeas: int, ncon: int, output: int, input: int) -> Channel:
        """The channel ``w[input] → z[output]`` of ``lft(P, K) = P11 + P12 Qy P21``."""
        b = partition(P, nmeas, ncon)
        if not (0 <= output < b.nz and 0 <= input < b.nw):
            raise ProblemError(
                f"channel (output={output}, input={input}) out of range: P has {b.nz} "
                f"performance outputs and {b.nw} exogenous inputs", key="specs")
        o, i = slice(output, output + 1), slice(input, input + 1)
        T0 = statespace(b.A, b.B1[:, i], b.C1[o], b.D11[o, i], b.dt)
        T1 = statespace(b.A, b.B2, b.C1[o], b.D12[o], b.dt)
        T2 = statespace(b.A, b.B1[:, i], b.C2, b.D21[:, i], b.dt)
        return cls(T0, T1, T2)


@dataclass(frozen=True)
class StepEnvelope:
    """Step-response envelope ``lower(t) ≤ y(t) ≤ upper(t)`` on the time samples ``t``.

    ``y`` is the unit-step response of the closed-loop channel ``w[input] → z[output]``
    of ``lft(P, K)``, or of ``channel`` if given (e.g. an unweighted map, see
    :class:`Channel`). Imposed exactly at the samples ``t`` (s; multiples of ``dt`` in
    discrete time), not between them. Use ``±inf`` for no bound at a sample.
    """

    t: Any
    lower: Any = -math.inf
    upper: Any = math.inf
    output: int = 0
    input: int = 0
    channel: Channel | None = None
    name: str | None = None

    @classmethod
    def overshoot_settling(cls, t, final: float, overshoot: float = 0.1,
                           settling_time: float | None = None, band: float = 0.02,
                           **kwargs) -> StepEnvelope:
        """Envelope of an overshoot bound and a settling band around ``final``.

        ``y(t) ≤ final + overshoot·|final|`` everywhere (``≥ final − overshoot·|final|``
        for a negative ``final``), and ``|y(t) − final| ≤ band·max(|final|, 1)`` for
        ``t ≥ settling_time``. A zero ``final`` (a disturbance response) uses the absolute
        band ``band`` and an absolute ``overshoot``.
        """
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        scale = abs(final) if final != 0 else 1.0
        upper = np.full(tt.shape, math.inf)
        lower = np.full(tt.shape, -math.inf)
        if final >= 0:
            upper[:] = final + overshoot * scale
        if final <= 0:
            lower[:] = final - overshoot * scale
        if settling_time is not None:
            late = tt >= settling_time
            upper[late] = np.minimum(upper[late], final + band * scale)
            lower[late] = np.maximum(lower[late], final - band * scale)
        return cls(t=tt, lower=lower, upper=upper, **kwargs)


@dataclass(frozen=True)
class PeakControl:
    """``|u_control(t)| ≤ bound`` at the samples ``t`` for a unit step in ``w[input]``.

    ``u`` is the control input of ``P`` (the controller's output, ``u = K y = Qy P21 w``);
    for the GIMC plant that is the inner-loop signal ``v``.
    """

    bound: float
    t: Any
    input: int = 0
    control: int = 0
    name: str | None = None


@dataclass(frozen=True)
class DCGain:
    """Equality ``Qy(0) = value`` (``Qy(z = 1)`` in discrete time); ``value`` nu×ny."""

    value: Any
    name: str | None = None


@dataclass(frozen=True)
class IntegralAction:
    """DC gain of Q that gives the GIMC inner (IMC) loop integral action.

    The inner loop of GIMC is an internal-model loop: at the nominal plant the disturbance
    passes to the output through ``1 − G_N Q`` (times ``S0``, see
    :mod:`lmi_gimc.formulation`), and the IMC controller ``Q (1 − G_N Q)^{-1}`` has an
    integrator exactly when ``Q(0) = G_N(0)^{-1}``: then the inner loop alone rejects
    constant disturbances, whatever K0 does. With the GIMC sign ``Q = −K = −Qy`` this is
    the equality ``Qy(0) = sign · G_N(0)^{-1}`` with ``sign = −1`` (the default); use
    ``sign = +1`` for a plant whose Youla parameter enters with the opposite sign.
    Requires a square ``G_N`` with finite, invertible DC gain.
    """

    G_N: Any
    sign: float = -1.0
    name: str | None = None

    def dc_gain(self) -> DCGain:
        G = as_statespace(self.G_N, name="G_N")
        if G.noutputs != G.ninputs:
            raise ProblemError("IntegralAction needs a square G_N", key="specs")
        G0 = frequency_response(G, [0.0])[0]
        if not np.all(np.isfinite(G0)) or np.linalg.cond(G0) > 1e12:
            raise ProblemError("IntegralAction: G_N(0) is not finite and invertible",
                               key="specs")
        return DCGain(self.sign * np.linalg.inv(G0.real), name=self.name or "IntegralAction")


@dataclass(frozen=True)
class HighFrequencyGain:
    """``σ̄(Qy(jω)) ≤ bound`` for ``ω ≥ omega_min`` (rad/s), e.g. noise amplification.

    Imposed on the grid points at and above ``omega_min``, at ``ω = ∞`` (where
    ``Qy(∞) = Θ_0``, so ``σ̄(Θ_0) ≤ bound``; Nyquist in discrete time), and refined like
    the H∞ bound: after each solve σ̄(Qy) is evaluated on a dense logarithmic grid above
    ``omega_min`` (``dense_points`` per decade) and the local maxima that exceed
    ``bound·(1 + tol)`` are added.
    """

    bound: float
    omega_min: float
    dense_points: int = 200
    name: str | None = None


_Spec = StepEnvelope | PeakControl | DCGain | IntegralAction | HighFrequencyGain


def _spec_name(spec, index: int) -> str:
    given = getattr(spec, "name", None)
    if given:
        return str(given)
    kind = type(spec).__name__
    if isinstance(spec, StepEnvelope):
        if spec.channel is not None:
            return f"{kind}#{index}(channel)"
        return f"{kind}#{index}(output={spec.output}, input={spec.input})"
    if isinstance(spec, PeakControl):
        return f"{kind}#{index}(bound={spec.bound:g}, input={spec.input})"
    if isinstance(spec, HighFrequencyGain):
        return f"{kind}#{index}(bound={spec.bound:g}, omega_min={spec.omega_min:g})"
    return f"{kind}#{index}"


@dataclass
class _Compiled:
    """A specification as constraints on θ: G θ ≤ h, A θ = b, σ̄(M0 + Σ θ M) ≤ bound."""

    name: str
    G: np.ndarray | None = None
    h: np.ndarray | None = None
    A: np.ndarray | None = None
    b: np.ndarray | None = None
    hf: HighFrequencyGain | None = None
    hf_grid: np.ndarray = field(default_factory=lambda: np.zeros(0))


# ---------------------------------------------------------------------------------------
# public helpers
# ---------------------------------------------------------------------------------------
def minimal_realization(sys, tol: float = 1e-12, *, return_bound: bool = False):
    """Remove the (numerically) uncontrollable and unobservable states of a stable system.

    Square-root balanced truncation that keeps every Hankel singular value above
    ``tol · σ_1``: the removed part changes the system by at most ``2 Σ σ_removed`` in H∞
    norm (Glover's bound), which with the default ``tol = 1e-12`` only takes out states
    that cancel to rounding. A zero system is returned without states.

    Returns the reduced system, and with ``return_bound`` also that H∞ error bound. The
    bound is only as accurate as the computed Hankel singular values: for a badly
    conditioned system (e.g. a Youla parameter with coefficients of 1e5) check the
    reduced system directly, as :func:`hinfsyn_youla` does.
    """
    S = as_statespace(sys)
    n = S.nstates
    A, B, C, D = (np.asarray(M, dtype=float) for M in (S.A, S.B, S.C, S.D))

    def out(R, bound):
        return (R, float(bound)) if return_bound else R

    if n == 0:
        return out(S, 0.0)
    A = A.reshape(n, n)
    B = B.reshape(n, S.ninputs)
    C = C.reshape(S.noutputs, n)
    if not is_stable(S):
        raise SystemError_("minimal_realization needs a stable system")
    if is_continuous(S):
        Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
        Wo = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    else:
        Wc = sla.solve_discrete_lyapunov(A, B @ B.T)
        Wo = sla.solve_discrete_lyapunov(A.T, C.T @ C)
    Lc = _psd_sqrt(Wc)
    Lo = _psd_sqrt(Wo)
    U, sv, Vt = np.linalg.svd(Lo.T @ Lc)
    if sv.size == 0 or sv[0] == 0:
        return out(statespace(np.zeros((0, 0)), np.zeros((0, S.ninputs)),
                              np.zeros((S.noutputs, 0)), D, S.dt), 0.0)
    r = int(np.sum(sv > tol * sv[0]))
    if r == n:
        return out(S, 0.0)
    si = 1.0 / np.sqrt(sv[:r])
    T = Lc @ Vt[:r].T * si[None, :]
    Ti = (si[:, None] * U[:, :r].T) @ Lo.T
    R = statespace(Ti @ A @ T, Ti @ B, C @ T, D, S.dt)
    return out(R, 2.0 * float(np.sum(sv[r:])))


def _psd_sqrt(W: np.ndarray) -> np.ndarray:
    """A factor L with L Lᵀ = W for a symmetric PSD W (eigenvalues clipped at 0)."""
    W = 0.5 * (W + W.T)
    lam, V = np.linalg.eigh(W)
    return V * np.sqrt(np.clip(lam, 0.0, None))[None, :]


def _dt_of(sys) -> float:
    if is_continuous(sys):
        return 0.0
    return 1.0 if sys.dt is True else float(sys.dt)


def _entry_zeros(A, B, C, D) -> np.ndarray:
    """Finite transmission zeros of every SISO entry (Rosenbrock pencil eigenvalues)."""
    n = A.shape[0]
    out = []
    for i in range(C.shape[0]):
        for j in range(B.shape[1]):
            M = np.block([[A, B[:, j:j + 1]], [C[i:i + 1], D[i:i + 1, j:j + 1]]])
            N = np.zeros_like(M)
            N[:n, :n] = np.eye(n)
            with np.errstate(all="ignore"):
                z = sla.eigvals(M, N)
            out.append(z[np.isfinite(z)])
    return np.concatenate(out) if out else np.zeros(0, dtype=complex)


def default_grid(P, basis: Basis | None = None, n_points: int = DEFAULT_GRID_POINTS,
                 ) -> np.ndarray:
    """Default logarithmic frequency grid (rad/s) for the Youla SOCP.

    From ``0.01·min`` to ``100·max`` of the nonzero pole and zero magnitudes of ``P``
    (zeros of each SISO entry) and of the basis poles; in discrete time magnitudes are
    those of the equivalent continuous poles ``|log z|/dt`` and the grid stops at the
    Nyquist frequency ``π/dt``. The limits ``ω = 0`` and ``ω = ∞`` (Nyquist) are not in
    this array: :func:`hinfsyn_youla` always adds them.
    """
    S = as_statespace(P, name="P")
    dt = _dt_of(S)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (S.A, S.B, S.C, S.D))
    n = S.nstates
    A = A.reshape(n, n)
    B = B.reshape(n, S.ninputs)
    C = C.reshape(S.noutputs, n)
    roots = [np.linalg.eigvals(A) if n else np.zeros(0), _entry_zeros(A, B, C, D)]
    if basis is not None:
        roots.append(np.asarray(basis.poles, dtype=complex))
    r = np.concatenate(roots)
    if dt > 0:
        with np.errstate(divide="ignore", invalid="ignore"):
            mags = np.abs(np.log(r.astype(complex))) / dt
    else:
        mags = np.abs(r)
    mags = mags[np.isfinite(mags) & (mags > 1e-12)]
    if mags.size == 0:
        lo, hi = 1e-2, 1e2
    else:
        lo, hi = 0.01 * mags.min(), 100.0 * mags.max()
    if dt > 0:
        nyq = math.pi / dt
        hi = min(hi, nyq)
        lo = min(lo, 1e-3 * nyq)
    return np.logspace(math.log10(lo), math.log10(hi), int(n_points))


def closed_loop_responses(P, nmeas: int, ncon: int, basis: Basis, omega):
    """Affine frequency responses of ``lft(P, K) = P11 + P12 Qy P21`` in θ.

    Parameters
    ----------
    omega : array (F,), rad/s; ``inf`` allowed in continuous time.

    Returns
    -------
    H0 : complex array (F, nz, nw)
        ``P11(jω)``.
    Htheta : complex array (F, nθ, nz, nw)
        ``φ_k(jω) P12(jω)[:, i] P21(jω)[j, :]`` for ``θ`` ordered as ``Θ[k, i, j]``
        flattened in C order (``nθ = n_functions · nu · ny``).
    """
    b = partition(P, nmeas, ncon)
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    S = b.to_statespace()
    R = np.empty((w.size, b.nz + b.ny, b.nw + b.nu), dtype=complex)
    fin = np.isfinite(w)
    if np.any(fin):
        R[fin] = frequency_response(S, w[fin])
    if not np.all(fin):
        R[~fin] = np.asarray(S.D, dtype=float)[None]
    nz, nw = b.nz, b.nw
    P11 = R[:, :nz, :nw]
    P12 = R[:, :nz, nw:]
    P21 = R[:, nz:, :nw]
    Phi = basis.frequency_response(w)
    Ht = np.einsum("fk,fai,fjb->fkijab", Phi, P12, P21, optimize=True)
    return P11, Ht.reshape(w.size, -1, nz, nw)


# ---------------------------------------------------------------------------------------
# constraint builders (vectorised over frequency)
# ---------------------------------------------------------------------------------------
def _real_vectors(H0: np.ndarray, Ht: np.ndarray, T: np.ndarray):
    """Vector responses (``nz = 1`` or ``nw = 1``) as real stacks in x (θ = T x):
    ``bb`` (F, 2q) and ``AT`` (F, 2q, nx) with the response ``bb + AT x`` (real parts, then
    imaginary parts)."""
    F, p, m = H0.shape
    q = p * m
    b0 = H0.reshape(F, q)
    Am = Ht.reshape(F, Ht.shape[1], q)
    bb = np.concatenate([b0.real, b0.imag], axis=1)  # (F, 2q)
    AA = np.concatenate([Am.real, Am.imag], axis=2)  # (F, nθ, 2q)
    return bb, np.einsum("fkr,kj->frj", AA, T)


def _embedded_blocks(H0: np.ndarray, Ht: np.ndarray, T: np.ndarray):
    """Matrix responses as the symmetric real embeddings ``[[0, Hr], [Hrᵀ, 0]]``,
    ``Hr = [[Re, −Im], [Im, Re]]`` (size ``n = 2(p + m)``), in x (θ = T x): ``M0``
    (F, n, n) and ``Mt`` (F, nx, n, n), the block ``M0 + Σ_j x_j Mt_j``."""
    def embed(Z):  # (..., p, m) complex -> (..., 2p, 2m) real
        top = np.concatenate([Z.real, -Z.imag], axis=-1)
        bot = np.concatenate([Z.imag, Z.real], axis=-1)
        return np.concatenate([top, bot], axis=-2)

    F, p, m = H0.shape
    E0 = embed(H0)                                 # (F, 2p, 2m)
    Et = np.einsum("fkab,kj->fjab", embed(Ht), T)  # (F, nx, 2p, 2m)
    n = 2 * (p + m)
    M0 = np.zeros((F, n, n))
    M0[:, :2 * p, 2 * p:] = E0
    M0[:, 2 * p:, :2 * p] = E0.transpose(0, 2, 1)
    Mt = np.zeros((F, Et.shape[1], n, n))
    Mt[:, :, :2 * p, 2 * p:] = Et
    Mt[:, :, 2 * p:, :2 * p] = Et.transpose(0, 1, 3, 2)
    return M0, Mt


def _norm_constraints(H0: np.ndarray, Ht: np.ndarray, x: cp.Variable, bound,
                      T: np.ndarray):
    """``σ̄(H0_i + Σ_k θ_k Ht_{i,k}) ≤ bound`` for every i, with ``θ = T x``.

    One batched SOC for vector-valued responses, else one PSD constraint per frequency of
    the real embedding ``[[bound·I, Hr], [Hrᵀ, bound·I]]`` with ``Hr = [[Re, −Im],
    [Im, Re]]``, as one batched PSD constraint on a stacked ``(F, n, n)`` expression.
    """
    F, p, m = H0.shape
    nx = T.shape[1]
    if F == 0:
        return []
    if p == 1 or m == 1:
        q = p * m
        bb, AT = _real_vectors(H0, Ht, T)
        # rows r·F + f, so that the reshape to (2q, F) puts frequency f in column f
        Abig = AT.transpose(1, 0, 2).reshape(2 * q * F, nx)
        bbig = bb.T.reshape(2 * q * F)
        X = cp.reshape(Abig @ x + bbig, (2 * q, F), order="C")
        return [cp.SOC(bound * np.ones(F), X, axis=0)]
    # MIMO: real embedding of H, size (2p, 2m); LMI of size 2(p + m)
    M0, Mt = _embedded_blocks(H0, Ht, T)
    n = M0.shape[1]
    Abig = Mt.transpose(0, 2, 3, 1).reshape(F * n * n, nx)
    eye = np.tile(np.eye(n).reshape(n * n), F)
    big = Abig @ x + M0.reshape(F * n * n) + bound * eye
    # one batched PSD constraint over the frequencies: compiles ~50x faster than a list
    # of F constraints (cvxpy then canonicalises with its SciPy backend, hence the warning
    # filtered in _solve)
    return [cp.constraints.PSD(cp.reshape(big, (F, n, n), order="C"))]


def _q_responses(basis: Basis, omega, nu: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """Responses of Qy itself: M0 = 0 (F, nu, ny), Mt (F, nθ, nu, ny)."""
    Phi = basis.frequency_response(omega)
    F, nf = Phi.shape
    Mt = np.zeros((F, nf, nu, ny, nu, ny), dtype=complex)
    for i in range(nu):
        for j in range(ny):
            Mt[:, :, i, j, i, j] = Phi
    return np.zeros((F, nu, ny), dtype=complex), Mt.reshape(F, nf * nu * ny, nu, ny)


def _channel_step(channel: Channel, basis: Basis, t: np.ndarray, nu: int, ny: int,
                  dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Step response of ``T0 + T1 Qy T2`` as ``s0(t) + S(t) θ``: (T,), (T, nθ).

    Scalar factors commute, so the contribution of ``Θ[k, i, j]`` is the step response of
    ``φ_k · T1[i] T2[j]``: one simulation of the basis column driven by ``T1[i] T2[j]``
    per (i, j), exact (matrix exponential).
    """
    def sys_of(X, shape, what):
        try:
            S = as_statespace(X, name=what)
        except Exception as err:  # noqa: BLE001 - report any conversion failure clearly
            raise ProblemError(f"channel {what} is not a system: {err}", key="specs") from err
        if (S.noutputs, S.ninputs) != shape:
            raise ProblemError(f"channel {what} is {S.noutputs}x{S.ninputs}, expected "
                               f"{shape[0]}x{shape[1]}", key="specs")
        if S.nstates and _dt_of(S) != dt:
            raise ProblemError(f"channel {what} has dt={S.dt}, the plant {dt}", key="specs")
        if S.nstates and not is_stable(S):
            raise ProblemError(f"channel {what} is unstable", key="specs")
        return S if S.nstates else statespace(np.zeros((0, 0)), np.zeros((0, S.ninputs)),
                                              np.zeros((S.noutputs, 0)), S.D, dt)

    T0 = sys_of(channel.T0, (1, 1), "T0")
    T1 = sys_of(channel.T1, (1, nu), "T1")
    T2 = sys_of(channel.T2, (ny, 1), "T2")
    s0 = step_response_ss(T0.A, T0.B, T0.C, T0.D, dt, t)[:, 0]
    Phi = basis.system()
    nf = basis.n_functions
    S = np.zeros((t.size, nf, nu, ny))
    for i in range(nu):
        for j in range(ny):
            G = Phi * (T1[0, i] * T2[j, 0])
            S[:, :, i, j] = step_response_ss(G.A, G.B, G.C, G.D, dt, t)
    return s0, S.reshape(t.size, nf * nu * ny)


def _times(t, dt: float, what: str) -> np.ndarray:
    tt = np.atleast_1d(np.asarray(t, dtype=float)).ravel()
    if tt.size == 0 or not np.all(np.isfinite(tt)) or np.any(tt < 0):
        raise ProblemError(f"{what}: time samples must be finite, >= 0 and not empty",
                           key="specs")
    if np.any(np.diff(tt) < 0):
        raise ProblemError(f"{what}: time samples must be nondecreasing", key="specs")
    if dt > 0 and np.any(np.abs(tt / dt - np.round(tt / dt)) > 1e-9 * np.maximum(1, tt / dt)):
        raise ProblemError(f"{what}: time samples must be multiples of dt={dt}", key="specs")
    return tt


def _drop_constant_rows(name: str, M: np.ndarray, v: np.ndarray, equality: bool):
    """Remove rows of ``M θ ≤ v`` (``= v``) that do not depend on θ, checking them.

    A row whose coefficients vanish (relative 1e-13 of the largest) is a condition on the
    plant alone; if it fails, no Q can meet the specification, which is reported at once
    (rather than handing the solver a row of zeros).
    """
    scale = max(float(np.abs(M).max()) if M.size else 0.0, 1.0)
    const = np.abs(M).max(axis=1) <= 1e-13 * scale if M.size else np.zeros(0, bool)
    if np.any(const):
        vals = v[const]
        tol = 1e-9 * np.maximum(1.0, np.abs(vals))
        bad = np.abs(vals) > tol if equality else vals < -tol
        if np.any(bad):
            raise InfeasibleError(
                f"the Youla SOCP is infeasible: specification {name} is infeasible on its "
                "own (a constraint that no Q can change fails: e.g. a step-response bound "
                "at t = 0 on a channel whose initial value is fixed)",
                status="infeasible", details={"infeasible_specs": [name]},
                hint="relax the named specification")
    return M[~const], v[~const]


def _compile_spec(spec, index: int, P, nmeas: int, ncon: int, basis: Basis,
                  dt: float) -> _Compiled:
    name = _spec_name(spec, index)
    b = partition(P, nmeas, ncon)
    nu, ny = b.nu, b.ny
    if isinstance(spec, IntegralAction):
        spec = spec.dc_gain()
    if isinstance(spec, DCGain):
        val = np.asarray(spec.value, dtype=float)
        try:
            val = np.broadcast_to(val, (nu, ny)) if val.ndim < 2 else val.reshape(nu, ny)
        except ValueError as err:
            raise ProblemError(f"{name}: value must be {nu}x{ny}, got shape {val.shape}",
                               key="specs") from err
        if not np.all(np.isfinite(val)):
            raise ProblemError(f"{name}: value must be finite", key="specs")
        _, Mt = _q_responses(basis, [0.0], nu, ny)
        A = Mt[0].real.reshape(-1, nu * ny).T  # (nu·ny, nθ)
        A, bv = _drop_constant_rows(name, A, val.reshape(nu * ny), equality=True)
        return _Compiled(name, A=A, b=bv)
    if isinstance(spec, StepEnvelope):
        t = _times(spec.t, dt, name)
        lo = np.broadcast_to(np.asarray(spec.lower, dtype=float), t.shape)
        up = np.broadcast_to(np.asarray(spec.upper, dtype=float), t.shape)
        if np.any(np.isnan(lo)) or np.any(np.isnan(up)) or np.any(lo > up):
            raise ProblemError(f"{name}: lower must be <= upper (no NaN)", key="specs")
        ch = spec.channel or Channel.from_plant(P, nmeas, ncon, spec.output, spec.input)
        s0, S = _channel_step(ch, basis, t, nu, ny, dt)
        fu, fl = np.isfinite(up), np.isfinite(lo)
        G = np.vstack([S[fu], -S[fl]])
        h = np.concatenate([up[fu] - s0[fu], -(lo[fl] - s0[fl])])
        G, h = _drop_constant_rows(name, G, h, equality=False)
        return _Compiled(name, G=G, h=h)
    if isinstance(spec, PeakControl):
        bound = float(spec.bound)
        if not (math.isfinite(bound) and bound >= 0):
            raise ProblemError(f"{name}: bound must be finite and >= 0", key="specs")
        if not (0 <= spec.input < b.nw and 0 <= spec.control < nu):
            raise ProblemError(f"{name}: input/control index out of range", key="specs")
        t = _times(spec.t, dt, name)
        i = slice(spec.input, spec.input + 1)
        T2 = statespace(b.A, b.B1[:, i], b.C2, b.D21[:, i], b.dt)
        T1 = np.zeros((1, nu))
        T1[0, spec.control] = 1.0
        _, S = _channel_step(Channel(0.0, T1, T2), basis, t, nu, ny, dt)
        G, h = _drop_constant_rows(name, np.vstack([S, -S]), np.full(2 * t.size, bound),
                                   equality=False)
        return _Compiled(name, G=G, h=h)
    if isinstance(spec, HighFrequencyGain):
        bound = float(spec.bound)
        wmin = float(spec.omega_min)
        if not (math.isfinite(bound) and bound >= 0):
            raise ProblemError(f"{name}: bound must be finite and >= 0", key="specs")
        if not (math.isfinite(wmin) and wmin >= 0):
            raise ProblemError(f"{name}: omega_min must be finite and >= 0", key="specs")
        if dt > 0 and wmin > math.pi / dt:
            raise ProblemError(f"{name}: omega_min above the Nyquist frequency", key="specs")
        return _Compiled(name, hf=spec)
    raise ProblemError(f"unknown specification {spec!r}; use StepEnvelope, PeakControl, "
                       "DCGain, IntegralAction or HighFrequencyGain", key="specs")


# ---------------------------------------------------------------------------------------
# solving
# ---------------------------------------------------------------------------------------
def _spec_constraints(c: _Compiled, x, T: np.ndarray, basis: Basis, grid: np.ndarray,
                      nu: int, ny: int, dt: float) -> list:
    """Constraints of one specification in the preconditioned variable x (θ = T x)."""
    cons = []
    if c.G is not None and c.G.shape[0]:
        G = c.G @ T
        scale = np.maximum(np.abs(G).max(axis=1), 1e-300)  # row scaling for the solver
        cons.append((G / scale[:, None]) @ x <= c.h / scale)
    if c.A is not None:
        A = c.A @ T
        scale = np.maximum(np.abs(A).max(axis=1), 1e-300)
        cons.append((A / scale[:, None]) @ x == c.b / scale)
    if c.hf is not None:
        w = _hf_points(c, grid, dt)
        M0, Mt = _q_responses(basis, w, nu, ny)
        cons += _norm_constraints(M0, Mt, x, float(c.hf.bound), T)
    return cons


def _preconditioner(Ht: np.ndarray) -> np.ndarray:
    """T with ``θ = T x`` making the stacked closed-loop map of x orthonormal.

    From the Gram matrix ``Re(Hᴴ H)`` of all frequency responses (eigenvectors scaled by
    ``1/√λ``). Eigenvalues are floored at ``1e-18·λ_max`` (below the rounding level of
    the Gram matrix, ~1e-16), so directions that barely act on the closed loop on the
    grid stay reachable: the singular seed problem needs coefficients of 1e7 in them.
    Without it the interior-point solver loses accuracy on large bases (the closed-loop
    responses of the basis functions are nearly collinear).
    """
    F, nth = Ht.shape[:2]
    M = Ht.transpose(0, 2, 3, 1).reshape(-1, nth)
    Gram = (M.conj().T @ M).real
    lam, V = np.linalg.eigh(0.5 * (Gram + Gram.T))
    top = max(float(lam[-1]), 1e-300)
    lam = np.maximum(lam, 1e-18 * top)
    return V / np.sqrt(lam)[None, :]


def _hf_points(c: _Compiled, grid: np.ndarray, dt: float) -> np.ndarray:
    wmin = float(c.hf.omega_min)
    top = math.inf if dt == 0 else math.pi / dt
    w = np.concatenate([grid[(grid >= wmin) & (grid <= top)], [wmin, top], c.hf_grid])
    return np.unique(w)


#: Clarabel settings tried, in order, when the default run stops on a numerical error:
#: found on the large singular seed problems (Laguerre(300, 40)), where the optimal
#: coefficients reach 1e7 and the default run can end in "NumericalError".
_CLARABEL_RETRIES = (
    {"equilibrate_enable": False},
    {"max_step_fraction": 0.9},
    {"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7},
)


@dataclass
class _Solution:
    theta: np.ndarray | None
    beta: float
    status: str
    build_time: float
    solve_time: float
    retries: int
    error: Exception | None = None


def _norm_rows(H0: np.ndarray, Ht: np.ndarray, T: np.ndarray, bound: float | None,
               nz: int) -> tuple[np.ndarray, np.ndarray, list]:
    """Conic rows of ``σ̄(H0_i + Σ_k θ_k Ht_{i,k}) ≤ bound`` (``None``: ≤ β, the last of
    ``nz`` variables) for Clarabel, ``s = b − A z`` in the cones returned (θ = T x).

    The same constraints as :func:`_norm_constraints`: one second-order cone per
    frequency for vector responses, else one PSD triangle cone per frequency of the real
    embedding ``[[βI, Hr], [Hrᵀ, βI]]``.
    """
    import clarabel

    F, p, m = H0.shape
    nth = T.shape[1]
    if F == 0:
        return np.zeros((0, nz)), np.zeros(0), []
    if p == 1 or m == 1:
        q = p * m
        bb, AT = _real_vectors(H0, Ht, T)  # v = AT x + bb
        A = np.zeros((F, 2 * q + 1, nz))
        b = np.zeros((F, 2 * q + 1))
        A[:, 1:, :nth] = -AT
        b[:, 1:] = bb
        if bound is None:
            A[:, 0, nth] = -1.0  # t = β
        else:
            b[:, 0] = bound
        return (A.reshape(F * (2 * q + 1), nz), b.reshape(-1),
                [clarabel.SecondOrderConeT(2 * q + 1)] * F)

    M0, Mt = _embedded_blocks(H0, Ht, T)
    n = M0.shape[1]
    ij, _, half = _svec_index(n)  # Clarabel's triangle order; the data are symmetric
    w = 2.0 * half                # 1 on the diagonal, √2 off it
    k = len(ij)
    A = np.zeros((F, k, nz))
    A[:, :, :nth] = -(Mt.reshape(F, nth, n * n)[:, :, ij] * w).transpose(0, 2, 1)
    eye = np.eye(n).reshape(n * n)[ij]  # 1 on the diagonal entries of the triangle
    b = M0.reshape(F, n * n)[:, ij] * w
    if bound is None:
        A[:, :, nth] = -eye
    else:
        b = b + bound * eye
    return A.reshape(F * k, nz), b.reshape(-1), [clarabel.PSDTriangleConeT(n)] * F


def _solve_direct(H0, Ht, compiled: list[_Compiled], basis, grid, nu, ny, dt,
                  solver_options, objective: bool, T: np.ndarray, t0: float) -> _Solution:
    """:func:`_solve` with Clarabel called directly on the conic data (no cvxpy)."""
    import clarabel
    import scipy.sparse as sp

    nth = Ht.shape[1]
    nz = nth + (1 if objective else 0)
    blocks: list[tuple[np.ndarray, np.ndarray, list]] = []
    eq_A, eq_b, in_A, in_b = [], [], [], []
    if objective:
        blocks.append(_norm_rows(H0, Ht, T, None, nz))
    for c in compiled:
        if c.A is not None:
            A = c.A @ T
            scale = np.maximum(np.abs(A).max(axis=1), 1e-300)
            eq_A.append(A / scale[:, None])
            eq_b.append(c.b / scale)
        if c.G is not None and c.G.shape[0]:
            G = c.G @ T
            scale = np.maximum(np.abs(G).max(axis=1), 1e-300)  # row scaling for the solver
            in_A.append(G / scale[:, None])
            in_b.append(c.h / scale)
        if c.hf is not None:
            w = _hf_points(c, grid, dt)
            M0, Mt = _q_responses(basis, w, nu, ny)
            blocks.append(_norm_rows(M0, Mt, T, float(c.hf.bound), nz))
    Arows, brows, cones = [], [], []
    for As, bs, kind in ((eq_A, eq_b, clarabel.ZeroConeT),
                         (in_A, in_b, clarabel.NonnegativeConeT)):
        if As:
            M = np.vstack(As)
            Arows.append(np.hstack([M, np.zeros((M.shape[0], nz - nth))]))
            brows.append(np.concatenate(bs))
            cones.append(kind(M.shape[0]))
    for A, b, cl in blocks:
        Arows.append(A)
        brows.append(b)
        cones += cl
    if not Arows:  # nothing to satisfy: θ = 0
        return _Solution(np.zeros(nth), math.nan, "optimal", time.perf_counter() - t0, 0.0, 0)
    A = sp.csc_matrix(np.vstack(Arows))
    b = np.concatenate(brows)
    q = np.zeros(nz)
    if objective:
        q[-1] = 1.0
    Pq = sp.csc_matrix((nz, nz))
    t1 = time.perf_counter()
    base = dict(solver_options or {})
    attempts = [base] + [{**base, **r} for r in _CLARABEL_RETRIES]
    solve_time = 0.0
    error: Exception | None = None
    status, z, retries = "solver_error", None, 0
    for k, opts in enumerate(attempts):
        retries = k
        try:
            settings = clarabel_settings(opts)
        except SolverError as err:
            # a bad option is the caller's error, not a numerical failure: no retries
            return _Solution(None, math.nan, "solver_error", time.perf_counter() - t0,
                             solve_time, retries, err)
        ts = time.perf_counter()
        try:
            sol = clarabel.DefaultSolver(Pq, q, A, b, cones, settings).solve()
        except Exception as err:  # noqa: BLE001 - Clarabel raises plain exceptions
            error = err
            solve_time += time.perf_counter() - ts
            status = "solver_error"
            continue
        solve_time += time.perf_counter() - ts
        status = clarabel_status(sol, opts, sol.x is not None)
        if status in _ACCEPTED or status in _INFEASIBLE:
            error = None
            z = np.asarray(sol.x, dtype=float) if status in _ACCEPTED else None
            break
    t2 = time.perf_counter()
    build = (t1 - t0) + max(0.0, (t2 - t1) - solve_time)
    ok = status in _ACCEPTED and z is not None
    th = T @ z[:nth] if ok else None
    bv = float(z[nth]) if ok and objective else math.nan
    return _Solution(th, bv, status, build, solve_time, retries, error)


def _solve(H0, Ht, compiled: list[_Compiled], basis, grid, nu, ny, dt, solver,
           solver_options, objective=True, interface: str = "direct") -> _Solution:
    """Build and solve the SOCP (retrying Clarabel with safer settings on failure).

    With Clarabel and ``interface="direct"`` the conic data go to Clarabel without cvxpy
    (:func:`_solve_direct`: no canonicalisation at each refinement iteration); otherwise
    through cvxpy.
    """
    t0 = time.perf_counter()
    nth = Ht.shape[1]
    T = _preconditioner(Ht)
    if interface == "direct" and str(solver).upper() == "CLARABEL":
        return _solve_direct(H0, Ht, compiled, basis, grid, nu, ny, dt, solver_options,
                             objective, T, t0)
    x = cp.Variable(nth)
    cons = []
    beta = cp.Variable()
    if objective:
        cons += _norm_constraints(H0, Ht, x, beta, T)
    for c in compiled:
        cons += _spec_constraints(c, x, T, basis, grid, nu, ny, dt)
    prob = cp.Problem(cp.Minimize(beta if objective else 0), cons)
    t1 = time.perf_counter()
    base = dict(solver_options or {})
    attempts = [base]
    if str(solver).upper() == "CLARABEL":
        attempts += [{**base, **r} for r in _CLARABEL_RETRIES]
    solve_time = 0.0
    error: Exception | None = None
    status = "solver_error"
    retries = 0
    for k, opts in enumerate(attempts):
        retries = k
        ts = time.perf_counter()
        try:
            with warnings.catch_warnings():
                # an inaccurate solution is reported through info["status"]; the design
                # is verified exactly whatever the solver's accuracy
                warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                warnings.filterwarnings("ignore", message="The problem has an expression "
                                        "with dimension greater than 2")
                prob.solve(solver=solver, **opts)
        except (TypeError, OverflowError, AttributeError) as err:
            # a bad option (cvxpy: "unrecognized solver setting"): no retries
            error = err
            solve_time += time.perf_counter() - ts
            status = "solver_error"
            break
        except (cp.error.SolverError, ValueError) as err:
            error = err
            solve_time += time.perf_counter() - ts
            status = "solver_error"
            continue
        stats = prob.solver_stats
        solve_time += (float(stats.solve_time) if stats and stats.solve_time
                       else time.perf_counter() - ts)
        status = str(prob.status)
        if status in _ACCEPTED or status in _INFEASIBLE:
            error = None
            break
    t2 = time.perf_counter()
    build = (t1 - t0) + max(0.0, (t2 - t1) - solve_time)
    ok = status in _ACCEPTED and x.value is not None
    th = T @ np.asarray(x.value, dtype=float) if ok else None
    bv = float(beta.value) if ok and objective and beta.value is not None else math.nan
    return _Solution(th, bv, status, build, solve_time, retries, error)


def _diagnose(compiled, H0, Ht, basis, grid, nu, ny, dt, solver, solver_options,
              interface: str = "direct"):
    """Names of the specifications responsible for infeasibility."""
    def feasible(subset):
        if not subset:
            return True
        sol = _solve(H0, Ht, subset, basis, grid, nu, ny, dt, solver, solver_options,
                     objective=False, interface=interface)
        return sol.status in _ACCEPTED
    alone = [c.name for c in compiled if not feasible([c])]
    if alone:
        return alone, "infeasible on its own" if len(alone) == 1 else "each infeasible alone"
    culprits = [c.name for c in compiled
                if feasible([d for d in compiled if d is not c])]
    if len(culprits) == 1:
        return culprits, "conflicts with the other specifications (leaving it out " \
                         "restores feasibility)"
    if culprits:
        return culprits, "conflict (leaving out any one of them restores feasibility)"
    return [c.name for c in compiled], "are jointly infeasible"


def _p22(P, nmeas: int, ncon: int, omega: np.ndarray) -> ct.StateSpace | None:
    """``P22`` as a small realisation, or None when it is identically zero.

    The balanced-truncated realisation is used only if it matches the full one to
    ``1e-10`` (relative) on ``omega``; otherwise the full realisation of P's states.
    """
    b = partition(P, nmeas, ncon)
    full = statespace(b.A, b.B2, b.C2, b.D22, b.dt)
    red = minimal_realization(full, 1e-12)
    if red.nstates == 0 and not np.any(np.asarray(red.D)):
        scale = np.abs(frequency_response(full, omega)).max()
        if scale == 0:
            return None
    Rf = frequency_response(full, omega)
    Rr = frequency_response(red, omega)
    if np.abs(Rf - Rr).max() <= 1e-10 * max(np.abs(Rf).max(), 1e-300):
        return red
    return full


def _feedback_controller(Qy: ct.StateSpace, P22: ct.StateSpace | None) -> ct.StateSpace:
    """``K = Qy (I + P22 Qy)^{-1}`` (positive-feedback convention); ``Qy`` if P22 = 0."""
    if P22 is None:
        return Qy
    # feedback(sys1, sys2, sign=-1) = sys1 (I + sys2 sys1)^{-1}
    return ct.feedback(Qy, P22, sign=-1)


def _merge(grid: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Sorted union, dropping new points within 1e-12 (relative) of existing ones."""
    if pts.size == 0:
        return grid
    pts = np.unique(pts)
    idx = np.clip(np.searchsorted(grid, pts), 1, grid.size - 1)
    near = np.minimum(np.abs(grid[idx] - pts), np.abs(grid[idx - 1] - pts))
    with np.errstate(invalid="ignore"):
        fresh = ~(near <= 1e-12 * np.maximum(np.abs(pts), 1e-300))
    return np.unique(np.concatenate([grid, pts[fresh]]))


def _local_maxima(values: np.ndarray, level: float, k: int) -> np.ndarray:
    """Indices of up to k largest local maxima of ``values`` above ``level``."""
    v = values
    if v.size < 3:
        idx = np.arange(v.size)
    else:
        inner = np.where((v[1:-1] >= v[:-2]) & (v[1:-1] >= v[2:]))[0] + 1
        idx = np.concatenate([inner, [0, v.size - 1]])
    idx = idx[v[idx] > level]
    return idx[np.argsort(v[idx])[::-1][:k]]


def _sigma(R: np.ndarray) -> np.ndarray:
    if R.shape[1] == 1 or R.shape[2] == 1:
        return np.sqrt(np.sum(np.abs(R) ** 2, axis=(1, 2)))
    return np.linalg.svd(R, compute_uv=False)[:, 0]


def _check_grid(grid, dt: float) -> np.ndarray:
    try:
        g = np.atleast_1d(np.asarray(grid, dtype=float)).ravel()
    except (TypeError, ValueError) as err:
        raise ProblemError(f"grid must be an array of frequencies in rad/s: {err}",
                           key="grid") from err
    if g.size == 0:
        raise ProblemError("the frequency grid is empty; give frequencies in rad/s or "
                           "grid=None for the default grid", key="grid")
    if np.any(np.isnan(g)) or np.any(g < 0):
        raise ProblemError("grid frequencies must be >= 0 and not NaN", key="grid")
    if dt > 0:
        if np.any(g > math.pi / dt * (1 + 1e-12)):
            raise ProblemError(f"grid frequencies must not exceed the Nyquist frequency "
                               f"pi/dt = {math.pi / dt:g} rad/s", key="grid")
    return g


def hinfsyn_youla(
    P,
    nmeas: int,
    ncon: int,
    *,
    basis: Basis | None = None,
    grid=None,
    specs: Sequence[_Spec] = (),
    tol: float = 1e-3,
    max_iter: int = 20,
    n_grid: int = DEFAULT_GRID_POINTS,
    solver: str = "CLARABEL",
    solver_options: dict[str, Any] | None = None,
    minimal_tol: float = 1e-12,
    interface: str = "direct",
) -> Design:
    """H∞ design of the Youla parameter over a stable basis, by SOCP on a refined grid.

    Parameters
    ----------
    P : control.StateSpace
        **Stable** generalized plant, inputs ``[w; u]``, outputs ``[z; y]``, continuous or
        discrete time.
    nmeas, ncon : int
        Number of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    basis : Basis, optional
        From :mod:`lmi_gimc.bases`, with the plant's time base. Default: ``Laguerre`` of
        order :data:`DEFAULT_ORDER` with its pole at ``√(min·max)`` of the plant's pole
        magnitudes (discrete: ``DiscreteLaguerre`` with the mapped pole ``exp(−a·dt)``).
        ``Qy = Σ_k Θ_k φ_k`` with ``Θ_k`` real ``ncon × nmeas`` matrices.
    grid : array of rad/s, optional
        Initial frequencies (default :func:`default_grid`, :data:`DEFAULT_GRID_POINTS`
        points). ``ω = 0`` and ``ω = ∞`` (Nyquist ``π/dt`` in discrete time) are always
        added. Empty raises :class:`ProblemError`.
    specs : sequence
        Optional convex specifications: :class:`StepEnvelope`, :class:`PeakControl`,
        :class:`DCGain`, :class:`IntegralAction`, :class:`HighFrequencyGain`.
    tol : float
        Relative refinement tolerance: stop when the exact norm is at most
        ``grid_bound·(1 + tol)`` (and the high-frequency bounds hold within ``tol``).
    max_iter : int
        Maximum number of solves; if the tolerance is not met a ``RuntimeWarning`` is
        issued and ``info["converged"]`` is False (the reported γ is still exact).
    n_grid : int
        Number of points of the default grid.
    solver, solver_options
        cvxpy solver name (default Clarabel) and keyword options.
    interface : {"direct", "cvxpy"}
        With Clarabel, ``"direct"`` (default) hands it the conic data of the SOCP without
        cvxpy (the program changes at every refinement iteration, and cvxpy's
        canonicalisation was ~15 % of a design); ``"cvxpy"`` builds the cvxpy problem.
        Other solvers always go through cvxpy.
    minimal_tol : float
        Relative Hankel-singular-value tolerance of :func:`minimal_realization` applied
        to ``Qy``. The reduction is used only if its H∞ error bound, amplified by
        ``‖P12‖∞‖P21‖∞``, is below ``1e-3·tol`` of the grid bound (else the exact basis
        realisation, which is controllable, is kept): with coefficients of 1e5 a
        "negligible" state can carry a visible part of the closed loop.

    Returns
    -------
    Design
        ``controller`` = ``K = Qy (I + P22 Qy)^{-1}`` (``= Qy`` when ``P22 = 0``, e.g. the
        GIMC plant, whose GIMC parameter is then ``Q = −K``); ``gamma`` = exact H∞ norm of
        ``lft(P, K)``; ``gamma_opt`` = the final grid bound β (a lower bound of the best
        exact norm over this basis, not an H∞ norm); ``gamma_opt_accuracy`` = ``gamma −
        β``; ``gamma_target`` = ``β·(1 + tol)``. ``info``: ``iterations``,
        ``grid_size``, ``grid_bound``, ``converged``, ``history`` (per iteration: grid
        size, grid bound, exact norm, peak frequency), ``compile_time``, ``solve_time``,
        ``status``, ``solver``, ``basis``, ``n_theta``, ``q_order``. ``certificate``:
        ``Q`` (the Youla parameter ``Qy``, minimal), ``theta`` (``(n_functions, ncon,
        nmeas)``), ``grid`` (final frequencies), ``grid_bound``.

    Raises
    ------
    LinearSystemError
        Unstable ``P`` (the parametrisation is around ``K = 0``; use ``method="lmi"``),
        a basis with another time base, an unstable basis pole.
    ProblemError
        Empty or invalid grid, malformed specification.
    InfeasibleError
        The specifications cannot be met; the message names them.
    SolverError
        The solver failed.
    """
    Ps = as_statespace(P, name="P")
    b = partition(Ps, nmeas, ncon)
    dt = _dt_of(Ps)
    if not is_stable(Ps):
        raise SystemError_(
            "the Youla method parametrises all controllers around K = 0, so it needs a "
            "stable generalized plant P; this P has unstable poles (max Re = "
            f"{np.max(np.linalg.eigvals(b.A).real):.4g}). Use method='lmi' or "
            "method='riccati' (a parametrisation around an observer-based controller is "
            "not implemented)."
        )
    if not (0 < tol < 1):
        raise ProblemError(f"tol must be in (0, 1), got {tol}", key="tol")
    if interface not in ("direct", "cvxpy"):
        raise ProblemError(f"interface must be 'direct' or 'cvxpy', got {interface!r}",
                           key="interface")
    if int(max_iter) < 1:
        raise ProblemError(f"max_iter must be >= 1, got {max_iter}", key="max_iter")
    if basis is None:
        basis = _default_basis(Ps, dt)
    if not isinstance(basis, Basis):
        raise SystemError_(f"basis must be a lmi_gimc.bases.Basis, got {type(basis).__name__}")
    if basis.dt != dt:
        raise SystemError_(
            f"basis time base dt={basis.dt} does not match the plant's dt={dt} "
            "(use FIR/DiscreteLaguerre with the plant's dt for a discrete plant)"
        )
    g = default_grid(Ps, basis, n_grid) if grid is None else _check_grid(grid, dt)
    top = math.inf if dt == 0 else math.pi / dt
    grid_now = np.unique(np.concatenate([g, [0.0, top]]))
    nu, ny = b.nu, b.ny
    compiled = [_compile_spec(s, i, Ps, nmeas, ncon, basis, dt) for i, s in enumerate(specs)]
    # dense grid for locating violations between grid points
    # (over the default range and the user's), 5 points per grid point, 1000 to 3000
    finite = grid_now[np.isfinite(grid_now) & (grid_now > 0)]
    ref = default_grid(Ps, basis, 2)
    lo = min(ref[0], finite.min()) if finite.size else ref[0]
    hi = max(ref[-1], finite.max()) if finite.size else ref[-1]
    dense = np.logspace(math.log10(lo), math.log10(hi),
                        int(np.clip(5 * len(finite), 1000, 3000)))

    P22 = _p22(Ps, nmeas, ncon, dense)
    # dense-grid responses of the affine closed loop (None: too large, use the realised
    # loop at each iteration instead)
    dense_affine = None
    if dense.size * basis.n_functions * nu * ny * b.nz * b.nw <= 4_000_000:
        dense_affine = closed_loop_responses(Ps, nmeas, ncon, basis, dense)
    history: list[dict[str, Any]] = []
    build_total = solve_total = 0.0
    retries = 0
    converged = False
    stop_reason = "max_iter reached"
    last = None  # (theta, beta, status, Qy, K, gamma_exact, grid)
    for it in range(1, int(max_iter) + 1):
        H0, Ht = closed_loop_responses(Ps, nmeas, ncon, basis, grid_now)
        sol = _solve(H0, Ht, compiled, basis, grid_now, nu, ny, dt, solver, solver_options,
                     interface=interface)
        build_total += sol.build_time
        solve_total += sol.solve_time
        retries += sol.retries
        if sol.status in _INFEASIBLE:
            names, why = _diagnose(compiled, H0, Ht, basis, grid_now, nu, ny, dt, solver,
                                   solver_options, interface)
            raise InfeasibleError(
                "the Youla SOCP is infeasible: specification(s) " + ", ".join(names)
                + f" {why}", status=sol.status,
                details={"infeasible_specs": names, "iteration": it},
                hint="relax the named specification, or enlarge the basis")
        if sol.theta is None:
            if last is None:
                raise SolverError(
                    f"the Youla SOCP was not solved by {solver}"
                    + (f": {sol.error}" if sol.error else ""), status=sol.status,
                    details={"error": str(sol.error)} if sol.error else None,
                    hint="solver='SCS', a smaller basis or a coarser grid",
                ) from sol.error
            # keep the design of the previous grid: it is verified exactly all the same
            stop_reason = f"solver failed on the refined grid (status {sol.status})"
            break
        theta, beta = sol.theta, sol.beta
        Theta = theta.reshape(basis.n_functions, nu, ny)
        Qy = basis.realize(Theta)
        K = _feedback_controller(Qy, P22)
        # the independent verification (closed loop, stability, exact norm); the last
        # one is handed to Design.from_controller, which then need not repeat it
        ver = verify_controller(Ps, K, nmeas, ncon)
        CL = ver["closed_loop"]
        gamma_exact, w_peak = ver["gamma"], ver["peak_frequency"]
        # cross-check on the dense grid: hinf_norm can miss an interior peak when its
        # first lower bound is ‖D‖ (the ω = ∞ / Nyquist value, where the SOCP optimum
        # often sits); refinement is driven by the larger of the two
        # (σ̄ of the affine form P11 + P12 Qy P21 on the dense grid: the same function as
        # the realised loop's response, from the plant's and the basis's responses,
        # computed once per design — 10× cheaper per iteration than the realised loop)
        if dense_affine is None:
            sig = _sigma(frequency_response(CL, dense))
        else:
            sig = _sigma(dense_affine[0] + np.einsum("fkab,k->fab", dense_affine[1], theta))
        k = int(np.argmax(sig))
        dense_max = float(sig[k])
        if sig[k] > gamma_exact * (1 + 1e-9):
            gamma_exact, w_peak = float(sig[k]), float(dense[k])
        last = (theta, beta, sol.status, Qy, K, gamma_exact, grid_now, ver, dense_max)
        level = beta * (1 + tol)
        new_pts: list[float] = []
        if gamma_exact > level:
            if math.isfinite(w_peak) and w_peak > 0:
                new_pts += [w_peak * f for f in (1.0, 0.99, 1.01, 0.999, 1.001)]
            new_pts += list(dense[_local_maxima(sig, level, 10)])
        hf_ok = True
        for c in compiled:
            if c.hf is None:
                continue
            wq = _hf_dense(c.hf, dense, dt)
            sq = _sigma(frequency_response(Qy, wq))
            # 1e-9 absolute: a bound of 0 is met to rounding
            bad = _local_maxima(sq, float(c.hf.bound) * (1 + tol) + 1e-9, 10)
            if bad.size:
                hf_ok = False
                c.hf_grid = np.unique(np.concatenate([c.hf_grid, wq[bad]]))
        history.append({
            "iteration": it,
            "grid_size": int(grid_now.size),
            "grid_bound": float(beta),
            "gamma_exact": float(gamma_exact),
            "peak_frequency": float(w_peak),
            "status": sol.status,
        })
        if gamma_exact <= level and hf_ok:
            converged = True
            stop_reason = "converged"
            break
        pts = np.asarray(new_pts, dtype=float)
        pts = pts[(pts >= 0) & (pts <= top)]
        grown = _merge(grid_now, pts)
        if grown.size == grid_now.size and hf_ok:
            # the peak sits on a grid point already: the bound is as tight as the
            # solver's accuracy allows
            stop_reason = "no new grid point (peak already on the grid)"
            break
        grid_now = grown
    theta, beta, status, Qy, K, gamma_exact, grid_final, ver, dense_max = last
    # minimal realisation of Qy, used only if the exact closed-loop norm does not suffer
    # (balanced truncation of an ill-conditioned Qy -- coefficients of 1e5 -- can move the
    # closed loop more than its computed error bound says)
    full_order = int(Qy.nstates)
    Qr = minimal_realization(Qy, minimal_tol)
    if Qr.nstates < Qy.nstates:
        Kr = _feedback_controller(Qr, P22)
        ver_r = verify_controller(Ps, Kr, nmeas, ncon)
        if ver_r["gamma"] <= gamma_exact + 1e-3 * tol * beta:
            Qy, K, ver = Qr, Kr, ver_r
            dense_max = float(_sigma(frequency_response(ver["closed_loop"], dense)).max())
    if not converged:
        warnings.warn(
            f"Youla grid refinement stopped ({stop_reason}) after {len(history)} "
            f"iteration(s) with exact norm {gamma_exact:.6g} vs grid bound {beta:.6g} "
            f"(tol {tol:g}); the reported gamma is the exact norm",
            RuntimeWarning, stacklevel=2)
    info = {
        "status": status,
        "solver": solver,
        "solver_retries": retries,
        "compile_time": build_total,
        "solve_time": solve_total,
        "iterations": len(history),
        "grid_size": int(grid_final.size),
        "grid_bound": float(beta),
        "converged": converged,
        "stop_reason": stop_reason,
        "history": history,
        "tol": tol,
        "basis": repr(basis),
        "n_theta": int(theta.size),
        "q_order": int(Qy.nstates),
        "q_order_basis": full_order,
        "specs": [c.name for c in compiled],
    }
    certificate = {
        "Q": Qy,
        "theta": theta.reshape(basis.n_functions, nu, ny),
        "basis": basis,
        "grid": grid_final,
        "grid_bound": float(beta),
    }
    design = Design.from_controller(
        "youla", Ps, nmeas, ncon, K,
        gamma_opt=beta,
        gamma_opt_accuracy=None,
        gamma_target=beta * (1 + tol),
        info=info,
        certificate=certificate,
        verification=ver,
    )
    # the best exact norm over this basis lies in [grid bound, delivered exact norm]
    design.gamma_opt_accuracy = max(0.0, design.gamma - beta)
    design.info["dense_grid_max"] = dense_max
    if dense_max > design.gamma * (1 + 1e-9):
        warnings.warn(
            f"hinf_norm reported {design.gamma:.9g} but the closed loop reaches "
            f"{dense_max:.9g} on a dense frequency grid: the exact-norm computation missed "
            "a peak; rely on info['dense_grid_max']", RuntimeWarning, stacklevel=2)
    return design


def _hf_dense(spec: HighFrequencyGain, dense: np.ndarray, dt: float) -> np.ndarray:
    wmin = float(spec.omega_min)
    top = dense.max() * 100 if dt == 0 else math.pi / dt
    start = max(wmin, 1e-12 * top)
    decades = max(math.log10(top / start), 1.0)
    w = np.logspace(math.log10(start), math.log10(top), int(spec.dense_points * decades) + 2)
    return np.unique(np.concatenate([[wmin], w]))


def _default_basis(P: ct.StateSpace, dt: float) -> Basis:
    """Laguerre basis of order DEFAULT_ORDER with its pole in the middle (log scale) of the
    plant's pole magnitudes, ``√(min·max)``; the mapped pole ``exp(−a·dt)`` in discrete
    time."""
    p = np.linalg.eigvals(np.asarray(P.A, dtype=float)) if P.nstates else np.zeros(0)
    if dt > 0:
        with np.errstate(divide="ignore"):
            m = np.abs(np.log(p.astype(complex))) / dt
    else:
        m = np.abs(p)
    m = m[np.isfinite(m) & (m > 1e-12)]
    a = float(math.sqrt(m.min() * m.max())) if m.size else 1.0
    if dt > 0:
        return DiscreteLaguerre(math.exp(-a * dt), DEFAULT_ORDER, dt)
    return Laguerre(a, DEFAULT_ORDER)
