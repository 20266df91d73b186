"""Youla-parameter H∞ design on a frequency grid, around an observer-based controller.

Parametrisation
---------------
A central controller with state feedback ``F`` and observer gain ``L`` (``A + B2F`` and
``A + LC2`` stable) generates every stabilising controller of ``P`` (positive feedback
``u = K y``, closed loop ``lft(P, K)``) as ``K = lft(J, Q0 + Q)``, ``Q`` stable
([ZDG96, Thm 12.8]; Boyd & Barratt, *Linear Controller Design: Limits of Performance*,
1991, ch. 7)::

    J = [[A + B2F + LC2 + LD22F, −L, B2 + LD22], [F, 0, I], [−(C2 + D22F), I, −D22]]

and every closed loop is affine in ``Q`` (doubly coprime factorisation)::

    lft(P, K) = T1 + T2 Q T3,   T1 = lft(P, lft(J, Q0)),
    T2 = (A + B2F, B2, C1 + D12F, D12),   T3 = (A + LC2, B1 + LD21, C2, D21).

``Q = 0`` is the central controller, so it is always in the search space. The central
controller (``central=``):

* ``"h2"`` (default): the H2/LQG controller of ``P`` (:mod:`lmi_gimc.synthesis.h2`;
  ``Q0`` is its feedthrough in discrete time). Where ``P`` is singular for H2 (``D12`` or
  ``D21`` rank deficient, or no stabilising Riccati solution) the gains are those of ``P``
  with the rows ``ε_u u`` added to ``z`` and the inputs ``ε_y v`` added to ``y``
  (``ε = 10⁻³`` of the peak gains of ``P12`` and ``P21``; if still needed, ``δ x`` and
  ``δ w_x`` with ``δ = ε``). With H2 gains ``T2`` is inner and ``T3`` co-inner up to
  constant factors: the best conditioned factors there are. Nothing of the H∞ methods
  enters.
* ``"zero"``: ``F = L = 0`` for a stable ``P``: ``K = Q (I + P22 Q)^{-1}``, the classical
  parametrisation around ``K = 0`` (``T1 = P11``, ``T2 = P12``, ``T3 = P21``).
* a stabilising controller ``K0``: ``Q0`` is ``K0``'s parameter for the H2 gains, so
  ``Q = 0`` is ``K0`` (``info["central"] = "given"``).

Basis
-----
``Q = Σ_k Θ_k φ_k`` over a stable basis (:mod:`lmi_gimc.bases`, ``Θ_k`` real ``nu × ny``).
By default (``basis=None`` or ``"gobf"``) the basis is a generalised orthonormal basis
(Takenaka–Malmquist; Ninness & Gustafsson 1997, Heuberger et al. 2005) on the poles of the
problem — those of the central closed loop (``A + B2F``, ``A + LC2``) and the stable image
of the generalized plant's (plant and weights) — grown step by step: step ``k`` uses that
pole set ``k + 1`` times and ``k`` real poles above the fastest problem pole (factors
:data:`EXTENSION_RATIO`), for the high bandwidth a singular problem's infimum needs. The
growth stops when the exact norm of a step improves on the previous one by less than
``basis_tol`` (relative), or at :data:`MAX_VARIABLES` coefficients (``info["basis_search"]``,
a :class:`BasisSearch`, reports the basis, its size and why it stopped). ``"laguerre"``
grows a Laguerre basis (pole at the geometric mean of the problem pole magnitudes) by
doubling its order. A given :class:`~lmi_gimc.bases.Basis` is used as it is.

Program
-------
On a grid ``ω_1 … ω_F`` (plus ``ω = 0`` and ``ω = ∞``, or Nyquist in discrete time)::

    minimise β  subject to  σ̄(T1(jω_i) + T2(jω_i) Q(jω_i) T3(jω_i)) ≤ β  for every i
                            + the optional specifications (linear / conic in θ)

For ``nz = 1`` or ``nw = 1`` σ̄ is a Euclidean norm (one second-order cone per frequency).
Otherwise each frequency gives a linear matrix inequality in ``t = β²`` of the smallest of
three equivalent forms: ``‖H‖² ≤ t`` as ``[[I, H], [Hᴴ, tI]] ⪰ 0`` (size ``nz + nw``); or,
with ``T2 = U [R; 0]`` (``U`` unitary) the rows of ``UᴴH`` split into ``X(θ)`` (``nu``
rows) and the constant ``C``, ``[[I, X], [Xᴴ, tI − CᴴC]] ⪰ 0`` (size ``nu + nw``); or the
same on the columns through ``T3`` (size ``nz + ny``). Complex matrices enter through
their real embeddings.

The optimum β is the **grid bound**: a lower bound of the best exact H∞ norm *over this
basis* (a maximum over finitely many frequencies), not over all controllers, and never an
H∞ norm itself. The grid is refined until the exact norm of the delivered closed loop
(:func:`lmi_gimc.hinf_norm`, cross-checked by σ̄ on a dense grid) is within ``tol`` of the
grid bound. A sound lower bound over *all* stabilising controllers is reported beside it:
the pointwise bound ``max_ω min_X σ̄(T1 + T2 X T3)`` over complex matrices ``X`` (Parrott's
theorem), on the dense grid (:func:`pointwise_lower_bound`; it ignores the interpolation
constraints of right-half-plane poles and zeros, so it can be far below the optimum).
Comparisons with other methods' γ are the caller's (:func:`lmi_gimc.compare`).

Specifications (all optional, each linear or conic in θ)
--------------------------------------------------------
They act on closed-loop maps and on ``R := K (I − P22 K)^{-1} = R1 + R2 Q R3`` (stable for
every stabilising ``K``; ``R = Q`` for ``central="zero"``; for the GIMC plant ``P22 = 0``
and ``R = K = −Q_GIMC``): :class:`StepEnvelope` (step response of a closed-loop channel or
of a :class:`Channel` ``T0 + T1 R T2``), :class:`PeakControl` (``|u(t)|`` for a step in
``w``), :class:`DCGain` / :class:`IntegralAction` (``R(0)``), :class:`HighFrequencyGain`
(``σ̄(R(jω)) ≤ bound`` above a frequency), :class:`HinfBound` (``‖lft(plant, K)‖∞ ≤
bound`` for another channel with the same ``u`` and ``y``, verified exactly). Time
responses are exact (matrix exponentials).
If the program is infeasible, each specification is tried alone and then each left out,
and :class:`InfeasibleError` names the culprits (``details["infeasible_specs"]``).

Numerics
--------
The variable is preconditioned, ``θ = T x`` with ``T`` from the Gram matrix of the stacked
closed-loop responses (:func:`_preconditioner`). Clarabel gets the conic data directly
(``interface="direct"``) or through cvxpy; on a numerical failure it is retried with safer
settings. Each factor is realised on a diagonally balanced state basis.

[ZDG96] K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*, Prentice Hall 1996.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import control as ct
import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from ..bases import (
    Basis,
    Laguerre,
    OrthonormalBasis,
    distinct_poles,
    pole_magnitudes,
    real_poles_at,
    stable_image,
    step_response_ss,
)
from ..errors import InfeasibleError, ProblemError, SolverError, SystemError_
from ..norms import largest_singular_values
from ..systems import (
    PlantBlocks,
    as_statespace,
    bordered_scaling,
    frequency_response,
    is_continuous,
    is_stable,
    lft,
    partition,
    sample_time,
    ss_matrices,
    statespace,
)
from .conic import INFEASIBLE, SOLVED, ConicData, faer_settings, run_clarabel, svec_index
from .h2 import h2_gains
from .result import Design, verify_controller

__all__ = [
    "hinfsyn_youla",
    "Parametrization",
    "AffineMap",
    "BasisSearch",
    "parametrize",
    "pointwise_lower_bound",
    "problem_poles",
    "basis_sequence",
    "Channel",
    "StepEnvelope",
    "PeakControl",
    "DCGain",
    "IntegralAction",
    "HighFrequencyGain",
    "HinfBound",
    "default_grid",
    "closed_loop_responses",
    "minimal_realization",
    "DEFAULT_GRID_POINTS",
    "DEFAULT_GRID_POINTS_MATRIX",
    "DEFAULT_BASIS_TOL",
    "MAX_VARIABLES",
    "DEFAULT_TIME_LIMIT",
    "EXTENSION_RATIO",
    "REGULARIZATION",
    "CLARABEL_DEFAULTS",
]

#: Number of logarithmically spaced points of the default grid: closed loops with one
#: performance output or one exogenous input (second-order cones), and the others (a
#: linear matrix inequality per frequency, ~15x costlier for the solver per frequency;
#: the refinement adds the frequencies where the coarser grid misses a peak).
DEFAULT_GRID_POINTS = 200
DEFAULT_GRID_POINTS_MATRIX = 40
#: Default relative improvement of the exact norm below which the basis stops growing.
DEFAULT_BASIS_TOL = 5e-3
#: Largest number of real coefficients θ of an automatically grown basis.
MAX_VARIABLES = 250
#: Default seconds for the growth of an automatic basis (``time_limit``).
DEFAULT_TIME_LIMIT = 20.0
#: A basis step stops refining its grid once its grid bound (a lower bound over the
#: basis) leaves less than this share of ``basis_tol`` to gain over the last step.
FUTILE_SHARE = 0.1
#: The stop reason of such a step.
FUTILE = "grid bound: no improvement possible"
#: Ratio between successive extension poles above the fastest problem pole.
EXTENSION_RATIO = 3.0
#: Relative regularisation of the central H2 design of a singular plant.
REGULARIZATION = 1e-3
#: Relative slack on the grid bound of the least-norm polish (:func:`_polish`).
POLISH_TOL = 2e-4
#: Solves of the polish at most: the first, then again on the grid with its peaks added
POLISH_SOLVES = 4


# ---------------------------------------------------------------------------------------
# specifications
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Channel:
    """A scalar map ``T0 + T1 R T2`` with ``R = K (I − P22 K)^{-1}``, affine in ``Q``.

    ``R`` is stable for every stabilising controller (for a stable ``P`` it is the
    classical Youla parameter of the parametrisation around ``K = 0``; for the GIMC plant,
    ``P22 = 0``, ``R = K = −Q_GIMC``). The factors must be stable.

    Parameters
    ----------
    T0 : 1×1 system (or scalar)
    T1 : 1×nu system (or array): left factor, e.g. a row of ``P12``.
    T2 : ny×1 system (or array): right factor, e.g. a column of ``P21``.

    Example (GIMC, open form, nominal inner disturbance response ``1 − G_N Q_GIMC`` with
    ``Q_GIMC = −R``): ``Channel(T0=1, T1=G_N, T2=1)``.
    """

    T0: Any
    T1: Any
    T2: Any

    @classmethod
    def from_plant(cls, P, nmeas: int, ncon: int, output: int, input: int) -> Channel:
        """The channel ``w[input] → z[output]`` of ``lft(P, K) = P11 + P12 R P21`` for a
        **stable** ``P`` (for any ``P`` use ``StepEnvelope(output=, input=)``)."""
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

    ``u`` is the control input of ``P`` (the controller's output ``u = K y``, the closed
    loop ``w → u``); for the GIMC plant that is the inner-loop signal ``v``.
    """

    bound: float
    t: Any
    input: int = 0
    control: int = 0
    name: str | None = None


@dataclass(frozen=True)
class DCGain:
    """Equality ``R(0) = value`` (``R(z = 1)`` in discrete time), ``value`` nu×ny, with
    ``R = K (I − P22 K)^{-1}`` (:class:`Channel`; for the GIMC plant ``R = −Q_GIMC``)."""

    value: Any
    name: str | None = None


@dataclass(frozen=True)
class IntegralAction:
    """DC gain of Q that gives the GIMC inner (IMC) loop integral action.

    The inner loop of GIMC is an internal-model loop: at the nominal plant the disturbance
    passes to the output through ``1 − G_N Q`` (times ``S0``, see
    :mod:`lmi_gimc.formulation`), and the IMC controller ``Q (1 − G_N Q)^{-1}`` has an
    integrator exactly when ``Q(0) = G_N(0)^{-1}``: then the inner loop alone rejects
    constant disturbances, whatever K0 does. With the GIMC sign ``Q = −K = −R`` this is
    the equality ``R(0) = sign · G_N(0)^{-1}`` with ``sign = −1`` (the default); use
    ``sign = +1`` for a plant whose parameter enters with the opposite sign.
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
    """``σ̄(R(jω)) ≤ bound`` for ``ω ≥ omega_min`` (rad/s), e.g. noise amplification,
    with ``R = K (I − P22 K)^{-1}`` (for the GIMC plant ``R = K = −Q_GIMC``).

    Imposed on the grid points at and above ``omega_min``, at ``ω = ∞`` (Nyquist in
    discrete time), and refined like
    the H∞ bound: after each solve σ̄(Qy) is evaluated on a dense logarithmic grid above
    ``omega_min`` (``dense_points`` per decade) and the local maxima that exceed
    ``bound·(1 + tol)`` are added.
    """

    bound: float
    omega_min: float
    dense_points: int = 200
    name: str | None = None


@dataclass(frozen=True)
class HinfBound:
    """``‖lft(plant, K)‖∞ ≤ bound``: an H∞ bound on another channel of the same loop.

    ``plant`` has the designed plant's control input ``u`` and measurement ``y`` (its
    last ``ncon`` inputs and ``nmeas`` outputs, with the same ``u → y`` block ``P22``);
    its other rows and columns are the channel, e.g. other rows of a stacked plant. Its
    closed loop is ``T0 + T1 R T2`` with ``R = K (I − P22 K)^{-1}`` at every frequency,
    hence affine in ``Q``; ``plant`` may be unstable, but not have poles on the stability
    boundary. Imposed on the grid (ω = 0 and ∞ included) and on its own refinement
    points; after each solve σ̄ is checked on the dense grid, and when the objective has
    converged the channel is verified exactly (:func:`verify_controller`), a miss adding
    its peak. Met when the exact norm is at most ``bound·(1 + rtol)``; the grid points
    carry ``bound·(1 + rtol/2)``, which leaves the program an interior where the map is
    on its bound for every Q (``T(0) = 1`` when K0 integrates). The dense check has
    ``dense_points`` per decade over the design's dense range.
    """

    plant: Any
    bound: float
    rtol: float = 1e-6
    dense_points: int = 1000
    name: str | None = None

    #: every frequency (the refinement code of HighFrequencyGain reads it)
    omega_min = 0.0


_Spec = StepEnvelope | PeakControl | DCGain | IntegralAction | HighFrequencyGain | HinfBound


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
    if isinstance(spec, HinfBound):
        return f"{kind}#{index}(bound={spec.bound:g})"
    return f"{kind}#{index}"


@dataclass
class _Compiled:
    """A specification as constraints on θ: ``G θ ≤ h``, ``A θ = b``, ``σ̄(R) ≤ bound``."""

    name: str
    G: np.ndarray | None = None
    h: np.ndarray | None = None
    A: np.ndarray | None = None
    b: np.ndarray | None = None
    hf: HighFrequencyGain | HinfBound | None = None
    hf_grid: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: the bounded map of ``hf`` (None: ``R`` itself, the youla map)
    amap: Any = None


# ---------------------------------------------------------------------------------------
# helpers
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


def _dt_of_blocks(b: PlantBlocks) -> float:
    if not b.dt:
        return 0.0
    return 1.0 if b.dt is True else float(b.dt)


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


# ---------------------------------------------------------------------------------------
# parametrisation of all stabilising controllers
# ---------------------------------------------------------------------------------------
def _sub(S: ct.StateSpace, rows, cols) -> ct.StateSpace:
    """The subsystem ``S[rows, cols]`` (index arrays or slices), all states kept."""
    A, B, C, D = ss_matrices(S)
    return statespace(A, B[:, cols], C[rows], D[rows][:, cols], S.dt)


def _balance(S: ct.StateSpace) -> ct.StateSpace:
    """``S`` on the state basis balancing ``[[|A|, |B|], [|C|, 0]]`` (powers of two)."""
    A, B, C, D = ss_matrices(S)
    if A.shape[0] == 0:
        return S
    t = 2.0 ** np.round(np.log2(bordered_scaling(A, B, C)))
    return statespace(A / t[:, None] * t[None, :], B / t[:, None], C * t[None, :], D, S.dt)


def _response(S: ct.StateSpace, omega: np.ndarray) -> np.ndarray:
    """Frequency response (F, p, m); ``ω = inf`` gives ``D`` (continuous time)."""
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    R = np.empty((w.size, S.noutputs, S.ninputs), dtype=complex)
    fin = np.isfinite(w)
    if np.any(fin):
        R[fin] = frequency_response(S, w[fin])
    if not np.all(fin):
        R[~fin] = np.asarray(S.D, dtype=float).reshape(S.noutputs, S.ninputs)[None]
    return R


@dataclass(frozen=True)
class AffineMap:
    """A map ``Z(Q) = Z0 + Z1 Q Z2``, affine in the Youla parameter ``Q`` (``nu × ny``).

    Attributes
    ----------
    Z0 : control.StateSpace, ``p × m``
    Z1 : control.StateSpace, ``p × nu``
    Z2 : control.StateSpace, ``ny × m``
        All three stable, on diagonally balanced state bases.
    """

    Z0: ct.StateSpace
    Z1: ct.StateSpace
    Z2: ct.StateSpace

    def responses(self, omega) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Z0(jω), Z1(jω), Z2(jω))``: shapes (F, p, m), (F, p, nu), (F, ny, m)."""
        return _response(self.Z0, omega), _response(self.Z1, omega), _response(self.Z2, omega)

    def entry(self, output: int, input: int) -> AffineMap:
        """The scalar map from input ``input`` to output ``output``."""
        o, i = [output], [input]
        return AffineMap(_sub(self.Z0, o, i), _sub(self.Z1, o, slice(None)),
                         _sub(self.Z2, slice(None), i))

    def realize(self, Q) -> ct.StateSpace:
        """A (non-minimal) realisation of ``Z0 + Z1 Q Z2``."""
        return self.Z0 + self.Z1 * as_statespace(Q, name="Q") * self.Z2


@dataclass(frozen=True)
class Parametrization:
    """Every stabilising controller of ``P`` as ``K = lft(J, Q0 + Q)``, ``Q`` stable.

    Built by :func:`parametrize` (module docstring for the formulas).

    Attributes
    ----------
    blocks : PlantBlocks
        The generalized plant.
    F : (nu, n) array
        State feedback of the central controller (``A + B2 F`` stable).
    L : (n, ny) array
        Observer gain (``A + L C2`` stable).
    Q0 : control.StateSpace
        The central controller's own parameter (``nu × ny``, stable).
    central : {"h2", "zero", "given"}
        How the central controller was chosen.
    regularization : float
        Relative ``ε`` of the regularised H2 design (0: the H2 gains of ``P`` itself).
    closed_loop : AffineMap
        ``w → z``: ``(T1, T2, T3)``.
    youla_map : AffineMap
        ``R = K (I − P22 K)^{-1}``: ``(R1, R2, R3)``.
    control : AffineMap
        ``w → u``.
    """

    blocks: PlantBlocks
    F: np.ndarray
    L: np.ndarray
    Q0: ct.StateSpace
    central: str
    regularization: float
    closed_loop: AffineMap
    youla_map: AffineMap
    control: AffineMap

    @property
    def central_poles(self) -> np.ndarray:
        """Poles of the central closed loop: ``eig(A + B2F)``, ``eig(A + LC2)``, ``Q0``."""
        b = self.blocks
        parts = [np.linalg.eigvals(b.A + b.B2 @ self.F), np.linalg.eigvals(b.A + self.L @ b.C2)]
        if self.Q0.nstates:
            parts.append(np.linalg.eigvals(ss_matrices(self.Q0)[0]))
        return np.concatenate(parts) if b.n or self.Q0.nstates else np.zeros(0, complex)

    def generator(self) -> ct.StateSpace:
        """``J`` with inputs ``[y; v]`` and outputs ``[u; e]`` (``K = lft(J, Q)``)."""
        return _generator(self.blocks, self.F, self.L)

    def controller(self, Q=None) -> ct.StateSpace:
        """``K = lft(J, Q0 + Q)`` (``Q = None``: the central controller)."""
        return _controller(self.blocks, self.F, self.L, self.Q0, Q)


def _generator(b: PlantBlocks, F: np.ndarray, L: np.ndarray) -> ct.StateSpace:
    nu, ny = b.nu, b.ny
    return statespace(b.A + b.B2 @ F + L @ b.C2 + L @ b.D22 @ F,
                      np.hstack([-L, b.B2 + L @ b.D22]),
                      np.vstack([F, -(b.C2 + b.D22 @ F)]),
                      np.block([[np.zeros((nu, ny)), np.eye(nu)], [np.eye(ny), -b.D22]]), b.dt)


def _controller(b: PlantBlocks, F, L, Q0: ct.StateSpace, Q=None) -> ct.StateSpace:
    Qt = Q0 if Q is None else Q0 + as_statespace(Q, name="Q")
    return lft(_generator(b, F, L), Qt, b.ny, b.nu)


def _factors(b: PlantBlocks, F: np.ndarray, L: np.ndarray):
    """``(T2, T3, R2, R3)`` of the module docstring (``R2 = (A + B2F, B2, F, I)``,
    ``R3 = (A + LC2, L, C2, I)``)."""
    AF = b.A + b.B2 @ F
    AL = b.A + L @ b.C2
    T2 = statespace(AF, b.B2, b.C1 + b.D12 @ F, b.D12, b.dt)
    T3 = statespace(AL, b.B1 + L @ b.D21, b.C2, b.D21, b.dt)
    R2 = statespace(AF, b.B2, F, np.eye(b.nu), b.dt)
    R3 = statespace(AL, L, b.C2, np.eye(b.ny), b.dt)
    return T2, T3, R2, R3


def _auxiliary_plants(b: PlantBlocks):
    """Generalized plants with the controller interface of ``b`` whose closed loops are
    ``R = K (I − P22 K)^{-1}`` (input added to ``y``, output ``u``) and ``w → u``."""
    n, nu, ny = b.n, b.nu, b.ny
    PR = statespace(b.A, np.hstack([np.zeros((n, ny)), b.B2]),
                    np.vstack([np.zeros((nu, n)), b.C2]),
                    np.block([[np.zeros((nu, ny)), np.eye(nu)], [np.eye(ny), b.D22]]), b.dt)
    PU = statespace(b.A, np.hstack([b.B1, b.B2]), np.vstack([np.zeros((nu, n)), b.C2]),
                    np.block([[np.zeros((nu, b.nw)), np.eye(nu)], [b.D21, b.D22]]), b.dt)
    return PR, PU


def _build(P: ct.StateSpace, b: PlantBlocks, F, L, Q0, central: str,
           reg: float) -> Parametrization:
    Kc = _controller(b, F, L, Q0)
    T2, T3, R2, R3 = (_balance(S) for S in _factors(b, F, L))
    PR, PU = _auxiliary_plants(b)
    T1 = _balance(lft(P, Kc, b.ny, b.nu))
    R1 = _balance(lft(PR, Kc, b.ny, b.nu))
    U1 = _balance(lft(PU, Kc, b.ny, b.nu))
    return Parametrization(b, F, L, Q0, central, reg, AffineMap(T1, T2, T3),
                           AffineMap(R1, R2, R3), AffineMap(U1, R2, T3))


def _gain_scales(A, B, C, D, dt: float, omega: np.ndarray) -> tuple[float, float]:
    """Gain scales of ``(A, B, C, D)`` on ``omega``: the geometric mean of the smallest
    and largest σ̄ (which near-integrating weights do not dominate), and the same at
    least 1e-3 of the largest (which the roll-off of a strictly proper map does not)."""
    if B.shape[1] == 0 or C.shape[0] == 0:
        return 1.0, 1.0
    R = _response(statespace(A, B, C, D, dt), omega)
    s = largest_singular_values(R)
    s = s[np.isfinite(s) & (s > 0)]
    if not s.size:
        return 1.0, 1.0
    g = math.sqrt(s.min() * s.max())
    return float(g), float(max(g, 1e-3 * s.max()))


def _regularized(b: PlantBlocks, eps_u: float, eps_y: float, delta: float) -> PlantBlocks:
    """``b`` with ``z`` extended by ``[ε_u u; δ x]`` and ``w`` by ``[ε_y v; δ w_x]``
    (``v`` added to ``y``, ``w_x`` to the state equation)."""
    n, nu, ny, nz, nw = b.n, b.nu, b.ny, b.nz, b.nw
    C1 = np.vstack([b.C1, np.zeros((nu, n)), delta * np.eye(n)])
    D12 = np.vstack([b.D12, eps_u * np.eye(nu), np.zeros((n, nu))])
    B1 = np.hstack([b.B1, np.zeros((n, ny)), delta * np.eye(n)])
    D21 = np.hstack([b.D21, eps_y * np.eye(ny), np.zeros((ny, n))])
    D11 = np.zeros((nz + nu + n, nw + ny + n))
    D11[:nz, :nw] = b.D11
    return PlantBlocks(b.A, B1, b.B2, C1, b.C2, D11, D12, D21, b.D22, b.dt)


def _boundary_distance(lam: np.ndarray, dt) -> np.ndarray:
    """Signed distance of eigenvalues into the stable region (``−Re λ``; ``1 − |λ|``)."""
    return 1.0 - np.abs(lam) if dt else -lam.real


def _marginal(b: PlantBlocks, g) -> bool:
    """Whether the H2 central loop has a pole at rounding distance from the stability
    boundary (below ``1e-12·max(1, ρ(A))``, discrete: ``1e-12``) and a million times
    closer to it than every pole of ``P`` off the boundary: the H2 optimum is not attained
    there (a zero of ``P12`` or ``P21`` on the boundary, e.g. an integrator of an inner
    loop), and rounding decides on which side the pole lands. ``False`` when every pole of
    ``P`` is on the boundary."""
    if b.n == 0:
        return False
    lam = np.linalg.eigvals(b.A)
    ref = np.abs(_boundary_distance(lam, b.dt))
    ref = ref[ref > 0]
    if not ref.size:
        return False
    loop = np.concatenate([np.linalg.eigvals(b.A + b.B2 @ g.F),
                           np.linalg.eigvals(b.A + g.L @ b.C2)])
    floor = 1e-12 if b.dt else 1e-12 * max(1.0, float(np.max(np.abs(lam))))
    worst = float(np.min(_boundary_distance(loop, b.dt)))
    return bool(worst < floor and worst < 1e-6 * float(np.min(ref)))


def _central_gains(b: PlantBlocks, omega: np.ndarray):
    """H2 gains of ``b``, regularised where ``b`` is singular (module docstring).

    ``b`` is regular when ``D12`` has full column rank and ``D21`` full row rank (to
    1e-12 relative); otherwise ``ε_u``, ``ε_y`` are :data:`REGULARIZATION` times the gain
    scales of ``P12`` and ``P21`` (:func:`_gain_scales`: the first, then the floored one,
    then both with ``δ``, while the Riccati equations fail or the central loop is
    marginal, :func:`_marginal`). Returns ``(ObserverGains,
    regularization)``. Raises :class:`SolverError` when even the regularised design fails
    (no stabilising observer-based controller: ``P`` is not stabilisable or detectable).
    """
    def full_rank(M, size):
        s = np.linalg.svd(M, compute_uv=False)
        return s.size == size and s.min() > 1e-12 * max(s.max(), 1e-300)

    regular = full_rank(b.D12, b.nu) and full_rank(b.D21, b.ny)
    su = _gain_scales(b.A, b.B2, b.C1, b.D12, b.dt, omega)
    sy = _gain_scales(b.A, b.B1, b.C2, b.D21, b.dt, omega)
    delta = REGULARIZATION * max(np.linalg.norm(b.C1, 2), np.linalg.norm(b.B1, 2), 1e-300)
    attempts = [(0.0, 0.0, 0.0)] if regular else []
    attempts += [(REGULARIZATION * su[k], REGULARIZATION * sy[k], dl)
                 for k, dl in ((0, 0.0), (1, 0.0), (0, delta), (1, delta))]
    err: Exception | None = None
    for eu, ey, dl in attempts:
        try:
            g = h2_gains(b if eu == 0 else _regularized(b, eu, ey, dl))
        except SolverError as e:
            err = e
            continue
        if _marginal(b, g):
            err = SolverError("the H2 central loop has a pole on the stability boundary")
            continue
        return g, (0.0 if eu == 0 else REGULARIZATION)
    raise SolverError("no stabilising observer-based central controller: the H2 Riccati "
                      "equations have no stabilising solution even regularised, or their "
                      "loop keeps a pole on the stability boundary (is P stabilisable by u "
                      "and detectable from y?)",
                      hint="check lmi_gimc.check_assumptions(P, nmeas, ncon)") from err


def _parameter_of(b: PlantBlocks, F, L, K0) -> ct.StateSpace:
    """The parameter ``Q0`` with ``K0 = lft(J, Q0)`` for the gains ``F``, ``L``.

    ``Q0`` maps the innovation ``e = y − C2 x̂ − D22 u`` to ``v = u − F x̂`` in the loop of
    ``K0`` with the observer ``x̂' = A x̂ + B2 u − L e``. Raises :class:`SystemError_` if
    ``K0`` does not stabilise ``P`` (then ``Q0`` is unstable).
    """
    K0 = as_statespace(K0, name="central")
    if (K0.ninputs, K0.noutputs) != (b.ny, b.nu):
        raise SystemError_(f"central controller is {K0.noutputs}x{K0.ninputs}; expected "
                           f"{b.nu}x{b.ny} (u = K y)")
    if is_continuous(K0) != (b.dt == 0) or (b.dt and K0.dt not in (True, b.dt)):
        raise SystemError_("central controller has another time base than P")
    Jt = statespace(b.A, np.hstack([-L, b.B2]), np.vstack([-F, b.C2]),
                    np.block([[np.zeros((b.nu, b.ny)), np.eye(b.nu)],
                              [np.eye(b.ny), b.D22]]), b.dt)
    Q0 = lft(Jt, K0, b.ny, b.nu)
    if Q0.nstates and not is_stable(Q0):
        raise SystemError_("the given central controller does not stabilise P")
    return Q0


def parametrize(P, nmeas: int, ncon: int, central="h2") -> Parametrization:
    """All stabilising controllers of ``P`` around a central controller.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (stabilisable by ``u``, detectable from ``y``).
    nmeas, ncon : int
    central : "h2", "zero" or a controller
        See the module docstring. ``"zero"`` needs a stable ``P``.

    Raises
    ------
    SystemError_
        ``"zero"`` with an unstable ``P``; a given controller that does not stabilise ``P``.
    SolverError
        No stabilising H2 gains.
    ProblemError
        An unknown ``central``.
    """
    Ps = as_statespace(P, name="P")
    b = partition(Ps, nmeas, ncon)
    nu, ny = b.nu, b.ny
    zero = statespace(np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((nu, 0)),
                      np.zeros((nu, ny)), b.dt)
    if isinstance(central, str) and central == "zero":
        if b.n and not is_stable(Ps):
            raise SystemError_(
                "central='zero' parametrises the controllers around K = 0, which needs a "
                "stable generalized plant P; this P has unstable poles (max Re = "
                f"{np.max(np.linalg.eigvals(b.A).real):.4g}); use central='h2'")
        return _build(Ps, b, np.zeros((nu, b.n)), np.zeros((b.n, ny)), zero, "zero", 0.0)
    if isinstance(central, str) and central != "h2":
        raise ProblemError(f"central must be 'h2', 'zero' or a controller, got {central!r}",
                           key="central")
    g, reg = _central_gains(b, _coarse_grid(Ps))
    if isinstance(central, str):
        # the discrete H2 feedthrough DK, unless it makes the loop ill-posed (a constant
        # Q0 is in every basis's span anyway: φ_0 = 1)
        well_posed = np.linalg.cond(np.eye(nu) + g.DK @ b.D22) < 1e8
        Q0 = statespace(zero.A, zero.B, zero.C, g.DK if well_posed else zero.D, b.dt)
        return _build(Ps, b, g.F, g.L, Q0, "h2", reg)
    return _build(Ps, b, g.F, g.L, _balance(_parameter_of(b, g.F, g.L, central)), "given",
                  reg)


def _coarse_grid(P: ct.StateSpace) -> np.ndarray:
    """60 frequencies over the default range, for gain estimates."""
    return default_grid(P, None, 60)


# ---------------------------------------------------------------------------------------
# frequency grids and responses
# ---------------------------------------------------------------------------------------
def default_grid(P, basis: Basis | None = None, n_points: int = DEFAULT_GRID_POINTS, *,
                 poles=()) -> np.ndarray:
    """Default logarithmic frequency grid (rad/s) for the Youla SOCP.

    From ``0.01·min`` to ``100·max`` of the nonzero pole and zero magnitudes of ``P``
    (zeros of each SISO entry), of the basis poles and of ``poles`` (e.g. the central
    closed loop's); in discrete time magnitudes are those of the equivalent continuous
    poles ``|log z|/dt`` and the grid stops at the Nyquist frequency ``π/dt``. The limits
    ``ω = 0`` and ``ω = ∞`` (Nyquist) are not in this array: :func:`hinfsyn_youla` always
    adds them.
    """
    S = as_statespace(P, name="P")
    dt = sample_time(S)
    A, B, C, D = ss_matrices(S)
    roots = [np.linalg.eigvals(A) if S.nstates else np.zeros(0), _entry_zeros(A, B, C, D),
             np.atleast_1d(np.asarray(poles, dtype=complex)).ravel()]
    if basis is not None:
        roots.append(np.asarray(basis.poles, dtype=complex))
    mags = pole_magnitudes(np.concatenate(roots), dt)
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


@dataclass(frozen=True)
class _Responses:
    """Factor responses on a grid: ``T1`` (F, nz, nw), ``T2`` (F, nz, nu), ``T3``
    (F, ny, nw) and the basis ``Phi`` (F, n_functions)."""

    T1: np.ndarray
    T2: np.ndarray
    T3: np.ndarray
    Phi: np.ndarray

    def tensor(self, T2=None, T3=None) -> np.ndarray:
        """``Ht[f, (k, i, j)] = φ_k T2[:, i] T3[j, :]`` (F, nθ, p, m), θ = vec(Θ[k, i, j])."""
        T2 = self.T2 if T2 is None else T2
        T3 = self.T3 if T3 is None else T3
        Ht = np.einsum("fk,fai,fjb->fkijab", self.Phi, T2, T3, optimize=True)
        return Ht.reshape(T2.shape[0], -1, T2.shape[1], T3.shape[2])

    def closed_loop(self, theta: np.ndarray) -> np.ndarray:
        """``T1 + T2 Q T3`` for the coefficients ``theta`` (n_functions, nu, ny)."""
        Qw = np.einsum("fk,kij->fij", self.Phi, theta)
        return self.T1 + self.T2 @ Qw @ self.T3


def _responses(amap: AffineMap, basis: Basis, omega) -> _Responses:
    Z0, Z1, Z2 = amap.responses(omega)
    return _Responses(Z0, Z1, Z2, basis.frequency_response(omega))


def closed_loop_responses(param: Parametrization, basis: Basis, omega):
    """Affine frequency responses of ``lft(P, K) = T1 + T2 Q T3`` in θ.

    Parameters
    ----------
    param : Parametrization
    basis : Basis
    omega : array (F,), rad/s; ``inf`` allowed in continuous time.

    Returns
    -------
    H0 : complex array (F, nz, nw)
        ``T1(jω)`` (the central closed loop).
    Htheta : complex array (F, nθ, nz, nw)
        ``φ_k(jω) T2(jω)[:, i] T3(jω)[j, :]`` for ``θ`` ordered as ``Θ[k, i, j]``
        flattened in C order (``nθ = n_functions · nu · ny``).
    """
    r = _responses(param.closed_loop, basis, omega)
    return r.T1, r.tensor()


def pointwise_lower_bound(param: Parametrization, omega) -> tuple[float, float]:
    """``max_ω min_X σ̄(T1 + T2 X T3)`` over complex matrices ``X``, and its frequency.

    A lower bound on the H∞ norm of **every** stabilising controller's closed loop (each
    is ``T1 + T2 Q T3`` with ``Q(jω)`` some matrix at each ω). By Parrott's theorem the
    inner minimum is ``max(σ̄(U2ᴴ T1), σ̄(T1 V2))`` with ``U2`` orthogonal to the range of
    ``T2`` and ``V2`` to the row space of ``T3``. Frequencies where ``T2`` or ``T3`` is
    rank deficient (a singular value below 1e-12 of the largest) are skipped, and so are
    those where either is below 1e-12 of its peak on ``omega``: both keep the bound sound
    (a skipped frequency only lowers the maximum).
    """
    T1, T2, T3 = param.closed_loop.responses(omega)
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    nz, nu = T2.shape[1:]
    ny, nw = T3.shape[1:]
    U, s2, _ = np.linalg.svd(T2)
    _, s3, Vh = np.linalg.svd(T3)
    keep = ((s2[:, -1] > 1e-12 * s2[:, 0]) & (s3[:, -1] > 1e-12 * s3[:, 0])
            & (s2[:, 0] > 1e-12 * s2[:, 0].max()) & (s3[:, 0] > 1e-12 * s3[:, 0].max()))
    vals = np.zeros(w.size)
    if nz > nu:
        rows = U[:, :, nu:].conj().transpose(0, 2, 1) @ T1
        vals = np.maximum(vals, largest_singular_values(rows))
    if nw > ny:
        cols = T1 @ Vh[:, ny:].conj().transpose(0, 2, 1)
        vals = np.maximum(vals, largest_singular_values(cols))
    vals = np.where(keep, vals, 0.0)
    k = int(np.argmax(vals))
    return float(vals[k]), (float(w[k]) if vals[k] > 0 else math.nan)




# ---------------------------------------------------------------------------------------
# specifications as constraints on θ
# ---------------------------------------------------------------------------------------
def _check_channel_part(X, shape, what: str, dt: float) -> ct.StateSpace:
    try:
        S = as_statespace(X, name=what)
    except Exception as err:  # noqa: BLE001 - report any conversion failure clearly
        raise ProblemError(f"channel {what} is not a system: {err}", key="specs") from err
    if (S.noutputs, S.ninputs) != shape:
        raise ProblemError(f"channel {what} is {S.noutputs}x{S.ninputs}, expected "
                           f"{shape[0]}x{shape[1]}", key="specs")
    if S.nstates and sample_time(S) != dt:
        raise ProblemError(f"channel {what} has dt={S.dt}, the plant {dt}", key="specs")
    if S.nstates and not is_stable(S):
        raise ProblemError(f"channel {what} is unstable", key="specs")
    if not S.nstates:
        return statespace(np.zeros((0, 0)), np.zeros((0, S.ninputs)),
                          np.zeros((S.noutputs, 0)), S.D, dt)
    return S


def _channel_map(channel: Channel, param: Parametrization) -> AffineMap:
    """``T0 + T1 R T2`` with ``R = R1 + R2 Q R3`` as an affine map in ``Q``."""
    b, dt = param.blocks, _dt_of_blocks(param.blocks)
    T0 = _check_channel_part(channel.T0, (1, 1), "T0", dt)
    T1 = _check_channel_part(channel.T1, (1, b.nu), "T1", dt)
    T2 = _check_channel_part(channel.T2, (b.ny, 1), "T2", dt)
    R = param.youla_map
    return AffineMap(T0 + T1 * R.Z0 * T2, T1 * R.Z1, R.Z2 * T2)


def _step_rows(amap: AffineMap, basis: Basis, t: np.ndarray,
               dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Step response of a scalar affine map as ``s0(t) + S(t) θ``: (T,), (T, nθ).

    Scalar factors commute, so the contribution of ``Θ[k, i, j]`` is the step response of
    ``φ_k · Z1[i] Z2[j]``: one simulation of the basis column driven by ``Z1[i] Z2[j]`` per
    (i, j), exact (matrix exponential).
    """
    Z0 = amap.Z0
    s0 = step_response_ss(*ss_matrices(Z0), dt, t)[:, 0]
    nu, ny = amap.Z1.ninputs, amap.Z2.noutputs
    Phi = basis.system()
    nf = basis.n_functions
    S = np.zeros((t.size, nf, nu, ny))
    for i in range(nu):
        for j in range(ny):
            G = Phi * (_sub(amap.Z1, [0], [i]) * _sub(amap.Z2, [j], [0]))
            S[:, :, i, j] = step_response_ss(*ss_matrices(G), dt, t)
    return s0, S.reshape(t.size, nf * nu * ny)


def _dc_rows(amap: AffineMap, basis: Basis, value: np.ndarray):
    """``Z(0) = value`` (``z = 1`` in discrete time) as ``A θ = b``."""
    Z0, Z1, Z2 = (M[0] for M in amap.responses([0.0]))
    phi = basis.frequency_response([0.0])[0].real  # (nf,)
    cols = np.einsum("k,ai,jb->kijab", phi, Z1.real, Z2.real).reshape(-1, value.size)
    return cols.T, (value - Z0.real).reshape(-1)


def _compile_dc(spec, name: str, param: Parametrization, basis: Basis) -> _Compiled:
    b = param.blocks
    nu, ny = b.nu, b.ny
    val = np.asarray(spec.value, dtype=float)
    try:
        val = np.broadcast_to(val, (nu, ny)) if val.ndim < 2 else val.reshape(nu, ny)
    except ValueError as err:
        raise ProblemError(f"{name}: value must be {nu}x{ny}, got shape {val.shape}",
                           key="specs") from err
    if not np.all(np.isfinite(val)):
        raise ProblemError(f"{name}: value must be finite", key="specs")
    A, bv = _dc_rows(param.youla_map, basis, val)
    A, bv = _drop_constant_rows(name, A, bv, equality=True)
    return _Compiled(name, A=A, b=bv)


def _compile_step(spec: StepEnvelope, name: str, param: Parametrization, basis: Basis,
                  dt: float) -> _Compiled:
    t = _times(spec.t, dt, name)
    lo = np.broadcast_to(np.asarray(spec.lower, dtype=float), t.shape)
    up = np.broadcast_to(np.asarray(spec.upper, dtype=float), t.shape)
    if np.any(np.isnan(lo)) or np.any(np.isnan(up)) or np.any(lo > up):
        raise ProblemError(f"{name}: lower must be <= upper (no NaN)", key="specs")
    b = param.blocks
    if spec.channel is not None:
        amap = _channel_map(spec.channel, param)
    else:
        if not (0 <= spec.output < b.nz and 0 <= spec.input < b.nw):
            raise ProblemError(
                f"channel (output={spec.output}, input={spec.input}) out of range: P has "
                f"{b.nz} performance outputs and {b.nw} exogenous inputs", key="specs")
        amap = param.closed_loop.entry(spec.output, spec.input)
    s0, S = _step_rows(amap, basis, t, dt)
    fu, fl = np.isfinite(up), np.isfinite(lo)
    G = np.vstack([S[fu], -S[fl]])
    h = np.concatenate([up[fu] - s0[fu], -(lo[fl] - s0[fl])])
    G, h = _drop_constant_rows(name, G, h, equality=False)
    return _Compiled(name, G=G, h=h)


def _compile_peak(spec: PeakControl, name: str, param: Parametrization, basis: Basis,
                  dt: float) -> _Compiled:
    b = param.blocks
    bound = float(spec.bound)
    if not (math.isfinite(bound) and bound >= 0):
        raise ProblemError(f"{name}: bound must be finite and >= 0", key="specs")
    if not (0 <= spec.input < b.nw and 0 <= spec.control < b.nu):
        raise ProblemError(f"{name}: input/control index out of range", key="specs")
    t = _times(spec.t, dt, name)
    s0, S = _step_rows(param.control.entry(spec.control, spec.input), basis, t, dt)
    G, h = _drop_constant_rows(name, np.vstack([S, -S]),
                               np.concatenate([bound - s0, bound + s0]), equality=False)
    return _Compiled(name, G=G, h=h)


@dataclass(frozen=True)
class _PlantMap:
    """``lft(plant, K) = T0 + T1 R T2`` with ``R = R1 + R2 Q R3``, pointwise in ω:
    ``responses`` gives ``(T0 + T1 R1 T2, T1 R2, R3 T2)``."""

    plant: ct.StateSpace
    nmeas: int
    ncon: int
    R: AffineMap

    def responses(self, omega) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        G = _response(self.plant, omega)
        pz, mw = G.shape[1] - self.nmeas, G.shape[2] - self.ncon
        T0, T1, T2 = G[:, :pz, :mw], G[:, :pz, mw:], G[:, pz:, :mw]
        R1, R2, R3 = self.R.responses(omega)
        return T0 + T1 @ R1 @ T2, T1 @ R2, R3 @ T2


def _bound_plant(spec: HinfBound, name: str, b: PlantBlocks, dt: float) -> ct.StateSpace:
    """``spec.plant`` checked against the designed plant's blocks ``b``."""
    try:
        Pc = as_statespace(spec.plant, name=f"{name}.plant")
    except Exception as err:  # noqa: BLE001 - report any conversion failure clearly
        raise ProblemError(f"{name}: plant is not a system: {err}", key="specs") from err
    if Pc.nstates and sample_time(Pc) != dt:
        raise ProblemError(f"{name}: plant has dt={Pc.dt}, the designed plant {dt}",
                           key="specs")
    if Pc.noutputs <= b.ny or Pc.ninputs <= b.nu:
        raise ProblemError(f"{name}: plant must have channel outputs and inputs besides "
                           f"y ({b.ny}) and u ({b.nu}); it is {Pc.noutputs}x{Pc.ninputs}",
                           key="specs")
    ev = np.linalg.eigvals(ss_matrices(Pc)[0]) if Pc.nstates else np.zeros(0)
    edge = np.abs(ev.real) if dt == 0 else np.abs(np.abs(ev) - 1.0)
    if np.any(edge <= 1e-10 * np.maximum(np.abs(ev), 1.0)):
        raise ProblemError(f"{name}: plant has a pole on the stability boundary",
                           key="specs")
    P22 = statespace(b.A, b.B2, b.C2, b.D22, b.dt)
    w = np.array([0.0, 0.1, 1.0, 10.0]) if dt == 0 else np.array([0.0, 0.3, 1.0, 2.0]) / dt
    mine = _response(P22, w)
    theirs = _response(Pc, w)[:, Pc.noutputs - b.ny:, Pc.ninputs - b.nu:]
    if not np.all(np.abs(mine - theirs) <= 1e-8 * (1.0 + np.abs(mine))):
        raise ProblemError(f"{name}: the plant's u -> y block differs from the designed "
                           "plant's P22 (the bound must act on the same loop)", key="specs")
    return Pc


def _compile_bound(spec: HinfBound, name: str, param: Parametrization,
                   dt: float) -> _Compiled:
    bound, rtol = float(spec.bound), float(spec.rtol)
    if not (math.isfinite(bound) and bound > 0):
        raise ProblemError(f"{name}: bound must be finite and > 0", key="specs")
    if not (0 < rtol < 0.1):
        raise ProblemError(f"{name}: rtol must be in (0, 0.1)", key="specs")
    if isinstance(spec.dense_points, bool) or not isinstance(spec.dense_points, int) \
            or spec.dense_points < 1:
        raise ProblemError(f"{name}: dense_points must be a positive integer", key="specs")
    b = param.blocks
    Pc = _bound_plant(spec, name, b, dt)
    if not verify_controller(Pc, param.controller(), b.ny, b.nu)["stable"]:
        raise ProblemError(f"{name}: the plant has modes no controller stabilises (its "
                           "loop with the central controller is unstable)", key="specs")
    return _Compiled(name, hf=spec, amap=_PlantMap(Pc, b.ny, b.nu, param.youla_map))


def _bounded_map(ctx, c: _Compiled):
    """The map a frequency-wise bound acts on: ``c.amap``, else ``R``."""
    return ctx.param.youla_map if c.amap is None else c.amap


def _compile_spec(spec, index: int, param: Parametrization, basis: Basis,
                  dt: float) -> _Compiled:
    name = _spec_name(spec, index)
    if isinstance(spec, IntegralAction):
        spec = spec.dc_gain()
    if isinstance(spec, DCGain):
        return _compile_dc(spec, name, param, basis)
    if isinstance(spec, StepEnvelope):
        return _compile_step(spec, name, param, basis, dt)
    if isinstance(spec, PeakControl):
        return _compile_peak(spec, name, param, basis, dt)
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
    if isinstance(spec, HinfBound):
        return _compile_bound(spec, name, param, dt)
    raise ProblemError(f"unknown specification {spec!r}; use StepEnvelope, PeakControl, "
                       "DCGain, IntegralAction, HighFrequencyGain or HinfBound",
                       key="specs")


# ---------------------------------------------------------------------------------------
# norm constraints: data (vectorised over frequency)
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _NormData:
    """``σ̄(H_i(θ)) ≤ bound`` at F frequencies, in one of two forms.

    ``kind = "soc"``: ``‖X0_i + Σ_k θ_k Xt_ik‖₂ ≤ β`` for vectors (F, q), (F, nθ, q).
    ``kind = "lmi"``: ``[[I, X], [Xᴴ, t I − G]] ⪰ 0`` with ``X = X0_i + Σ θ_k Xt_ik``
    (F, a, c), (F, nθ, a, c) and the constant Hermitian ``G`` (F, c, c): ``σ̄(H)² ≤ t``.
    """

    kind: str
    X0: np.ndarray
    Xt: np.ndarray
    G: np.ndarray | None = None
    #: (F, n_functions): ``Xt[f, (k, i, j)] = coef[f, k] · Xt[f, (0, i, j)]`` (φ_0 = 1)
    coef: np.ndarray | None = None


def _norm_data(r: _Responses) -> _NormData:
    """Constraint data of ``σ̄(T1 + T2 Q T3)`` in the smallest equivalent form."""
    F, p, m = r.T1.shape
    nu, ny = r.T2.shape[2], r.T3.shape[1]
    if p == 1 or m == 1:
        return _NormData("soc", r.T1.reshape(F, p * m), r.tensor().reshape(F, -1, p * m))
    sizes = {"full": p + m, "rows": nu + m if nu < p else math.inf,
             "cols": p + ny if ny < m else math.inf}
    form = min(sizes, key=sizes.get)
    if form == "rows":  # UᴴH = [X(θ); C], C constant
        U = np.linalg.svd(r.T2)[0]
        U1h = U[:, :, :nu].conj().transpose(0, 2, 1)
        C = U[:, :, nu:].conj().transpose(0, 2, 1) @ r.T1
        return _NormData("lmi", U1h @ r.T1, r.tensor(T2=U1h @ r.T2),
                         C.conj().transpose(0, 2, 1) @ C, r.Phi)
    if form == "cols":  # H V = [X'(θ), D'], D' constant; X = X'ᴴ
        Vh = np.linalg.svd(r.T3)[2]
        V1 = Vh[:, :ny].conj().transpose(0, 2, 1)
        Dp = r.T1 @ Vh[:, ny:].conj().transpose(0, 2, 1)
        Xt = r.tensor(T3=r.T3 @ V1).conj().transpose(0, 1, 3, 2)
        return _NormData("lmi", (r.T1 @ V1).conj().transpose(0, 2, 1), Xt,
                         Dp @ Dp.conj().transpose(0, 2, 1), r.Phi.conj())
    return _NormData("lmi", r.T1, r.tensor(), np.zeros((F, m, m), dtype=complex), r.Phi)


def _fixed_norm_data(r: _Responses) -> _NormData:
    """``σ̄(T1 + T2 Q T3)`` uncompressed (for a fixed bound)."""
    F, p, m = r.T1.shape
    if p == 1 or m == 1:
        return _NormData("soc", r.T1.reshape(F, p * m), r.tensor().reshape(F, -1, p * m))
    return _NormData("lmi", r.T1, r.tensor(), np.zeros((F, m, m), dtype=complex))


def _embed(Z: np.ndarray) -> np.ndarray:
    """Real embedding ``[[Re, −Im], [Im, Re]]`` of complex (..., a, c) -> (..., 2a, 2c)."""
    top = np.concatenate([Z.real, -Z.imag], axis=-1)
    bot = np.concatenate([Z.imag, Z.real], axis=-1)
    return np.concatenate([top, bot], axis=-2)


def _lmi_blocks(d: _NormData, T: np.ndarray):
    """The LMI as ``M0 + Σ_j x_j Mx_j + t Mt`` (θ = T x): ``M0`` (F, n, n), ``Mx``
    (F, nx, n, n), ``Mt`` (n, n), ``n = 2(a + c)``."""
    F, a, c = d.X0.shape
    E0 = _embed(d.X0)
    Et = np.einsum("fkab,kj->fjab", _embed(d.Xt), T)
    n = 2 * (a + c)
    M0 = np.zeros((F, n, n))
    M0[:, :2 * a, :2 * a] = np.eye(2 * a)
    M0[:, :2 * a, 2 * a:] = E0
    M0[:, 2 * a:, :2 * a] = E0.transpose(0, 2, 1)
    M0[:, 2 * a:, 2 * a:] = -_embed(d.G)
    Mx = np.zeros((F, Et.shape[1], n, n))
    Mx[:, :, :2 * a, 2 * a:] = Et
    Mx[:, :, 2 * a:, :2 * a] = Et.transpose(0, 1, 3, 2)
    Mt = np.zeros((n, n))
    Mt[2 * a:, 2 * a:] = np.eye(2 * c)
    return M0, Mx, Mt


def _soc_vectors(d: _NormData, T: np.ndarray):
    """Real stacks of the SOC form in x (θ = T x): ``bb`` (F, 2q), ``AT`` (F, 2q, nx)."""
    bb = np.concatenate([d.X0.real, d.X0.imag], axis=1)
    AA = np.concatenate([d.Xt.real, d.Xt.imag], axis=2)  # (F, nθ, 2q)
    return bb, np.einsum("fkr,kj->frj", AA, T)


def _preconditioner(d: _NormData) -> np.ndarray:
    """T with ``θ = T x`` making the stacked closed-loop map of x orthonormal.

    From the Gram matrix ``Re(Σ Xtᴴ Xt)`` of the objective's responses (eigenvectors scaled
    by ``1/√λ``). Eigenvalues are floored at ``1e-18·λ_max`` (below the rounding level of
    the Gram matrix, ~1e-16), so directions that barely act on the closed loop on the grid
    stay reachable (a singular problem needs coefficients of 1e7 in them). Without it the
    interior-point solver loses accuracy on large bases (the closed-loop responses of the
    basis functions are nearly collinear).
    """
    nth = d.Xt.shape[1]
    M = np.moveaxis(d.Xt, 1, -1).reshape(-1, nth)
    Gram = (M.conj().T @ M).real
    lam, V = np.linalg.eigh(0.5 * (Gram + Gram.T))
    top = max(float(lam[-1]), 1e-300)
    lam = np.maximum(lam, 1e-18 * top)
    return V / np.sqrt(lam)[None, :]


# ---------------------------------------------------------------------------------------
# solving: Clarabel directly, or cvxpy
# ---------------------------------------------------------------------------------------
#: Clarabel settings of the direct interface before the user's ``solver_options``: the
#: PSD cones of the matrix case are small dense blocks, which chordal decomposition only
#: splits into overlapping pieces (docs/youla.md, "Program and grid").
CLARABEL_DEFAULTS = MappingProxyType({"chordal_decomposition_enable": False})

#: Clarabel settings tried, in order, when the default run stops on a numerical error:
#: found on large singular problems, where the optimal coefficients reach 1e7 and the
#: default run can end in "NumericalError".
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


@dataclass(frozen=True)
class _Program:
    """What one SOCP consists of: the closed loop's norm data (the objective, or with
    ``minimize=False`` only the preconditioner of a feasibility problem), the compiled
    specifications and their high-frequency data on the current grid."""

    objective: _NormData
    minimize: bool
    compiled: list
    hf: list  # (_NormData, bound) per HighFrequencyGain
    nth: int
    #: set: minimise ‖θ‖₂ subject to σ̄ ≤ this bound instead (the least-norm polish)
    least_norm_bound: float | None = None


def _cone_rows(d: _NormData, T: np.ndarray, nvar: int, bound: float | None):
    """Clarabel rows ``s = b − A z`` of ``σ̄ ≤ bound`` (None: ≤ the objective variable, the
    last of ``nvar``: β for SOC data, t = β² for LMI data)."""
    import clarabel

    F = d.X0.shape[0]
    nx = T.shape[1]
    if F == 0:
        return np.zeros((0, nvar)), np.zeros(0), []
    if d.kind == "soc":
        bb, AT = _soc_vectors(d, T)
        k = bb.shape[1] + 1
        A = np.zeros((F, k, nvar))
        b = np.zeros((F, k))
        A[:, 1:, :nx] = -AT
        b[:, 1:] = bb
        if bound is None:
            A[:, 0, nvar - 1] = -1.0
        else:
            b[:, 0] = bound
        return A.reshape(F * k, nvar), b.reshape(-1), [clarabel.SecondOrderConeT(k)] * F
    M0, Mx, Mt = _lmi_blocks(d, T)
    n = M0.shape[1]
    ij, _, half = svec_index(n)  # Clarabel's triangle order; the data are symmetric
    w = 2.0 * half                # 1 on the diagonal, √2 off it
    k = len(ij)
    A = np.zeros((F, k, nvar))
    A[:, :, :nx] = -(Mx.reshape(F, nx, n * n)[:, :, ij] * w).transpose(0, 2, 1)
    b = M0.reshape(F, n * n)[:, ij] * w
    mt = Mt.reshape(n * n)[ij] * w
    if bound is None:
        A[:, :, nvar - 1] = -mt
    else:
        b = b + bound**2 * mt
    return A.reshape(F * k, nvar), b.reshape(-1), [clarabel.PSDTriangleConeT(n)] * F


def _lifted_lmi_rows(d: _NormData, T: np.ndarray, nvar: int, bound: float | None):
    """:func:`_cone_rows` of LMI data with per-frequency auxiliary variables, as sparse
    ``(A, b, cones)`` on ``z = [x; r_1 … r_F; last]``.

    ``X_f`` depends on θ only through ``Q(jω_f)``, i.e. through ``2·nu·ny`` reals
    ``r_f = [Re z_f; Im z_f]`` with ``z_f[ij] = Σ_k coef[f, k] θ_kij``: the cone rows of
    frequency f involve ``r_f`` alone and ``2·nu·ny`` equality rows tie ``r_f`` to ``x``.
    The solver's factorisation then couples the dense ``x`` columns to ``2·nu·ny`` rows
    per frequency instead of the whole cone (36 rows for a 2×2 plant).
    """
    import clarabel
    import scipy.sparse as sp

    F, nth = d.Xt.shape[:2]
    nf = d.coef.shape[1]
    m = nth // nf
    nx = T.shape[1]
    B = d.Xt[:, :m]                                    # (F, m, a, c): φ_0 = 1
    lifted = _NormData("lmi", d.X0, np.concatenate([B, 1j * B], axis=1), d.G)
    M0, Mr, Mt = _lmi_blocks(lifted, np.eye(2 * m))    # Mr: (F, 2m, n, n)
    n = M0.shape[1]
    ij, _, half = svec_index(n)
    w = 2.0 * half
    k = len(ij)
    cone_vals = -(Mr.reshape(F, 2 * m, n * n)[:, :, ij] * w).transpose(0, 2, 1)  # (F,k,2m)
    rows_c = np.arange(F * k).reshape(F, k)
    cols_r = nx + np.arange(F * 2 * m).reshape(F, 2 * m)
    Ac = sp.coo_matrix((cone_vals.ravel(), (np.repeat(rows_c, 2 * m, axis=1).ravel(),
                                            np.tile(cols_r, (1, k)).ravel())),
                       shape=(F * k, nvar))
    mt = Mt.reshape(n * n)[ij] * w
    bc = (M0.reshape(F, n * n)[:, ij] * w).reshape(-1)
    if bound is None:
        Ac = Ac + sp.coo_matrix((np.tile(-mt, F), (np.arange(F * k), np.full(F * k, nvar - 1))),
                                shape=(F * k, nvar))
    else:
        bc = bc + bound**2 * np.tile(mt, F)
    # equality rows: r_f − C_f T x = 0, C_f = [Re; Im] of coef[f, k] δ(ij)
    Cz = np.einsum("fk,ij->fikj", d.coef, np.eye(m)).reshape(F, m, nth)
    Cx = np.concatenate([Cz.real, Cz.imag], axis=1) @ T           # (F, 2m, nx)
    Ae = sp.hstack([sp.csr_matrix(-Cx.reshape(F * 2 * m, nx)), sp.identity(F * 2 * m),
                    sp.csr_matrix((F * 2 * m, nvar - nx - F * 2 * m))])
    A = sp.vstack([Ae, Ac]).tocsc()
    cones = [clarabel.ZeroConeT(F * 2 * m)] + [clarabel.PSDTriangleConeT(n)] * F
    return A, np.concatenate([np.zeros(F * 2 * m), bc]), cones


def _linear_rows(compiled, T: np.ndarray):
    """Scaled equality and inequality rows of the specifications in x (θ = T x)."""
    eq_A, eq_b, in_A, in_b = [], [], [], []
    for c in compiled:
        if c.A is not None and c.A.shape[0]:
            A = c.A @ T
            scale = np.maximum(np.abs(A).max(axis=1), 1e-300)
            eq_A.append(A / scale[:, None])
            eq_b.append(c.b / scale)
        if c.G is not None and c.G.shape[0]:
            G = c.G @ T
            scale = np.maximum(np.abs(G).max(axis=1), 1e-300)  # row scaling for the solver
            in_A.append(G / scale[:, None])
            in_b.append(c.h / scale)
    return eq_A, eq_b, in_A, in_b


def _clarabel_data(prog: _Program, T: np.ndarray):
    """The whole program in Clarabel's form (:class:`~lmi_gimc.synthesis.conic.ConicData`),
    or None if empty.

    Variables ``z = [x; aux; last]``: ``aux`` the per-frequency variables of a lifted LMI
    objective (:func:`_lifted_lmi_rows`), ``last`` the objective variable (β, t = β², or
    the norm bound of the least-norm polish), present when minimising.
    """
    import clarabel
    import scipy.sparse as sp

    nx = T.shape[1]
    obj = prog.objective
    lifted = prog.minimize and obj.kind == "lmi" and obj.coef is not None
    n_aux = obj.X0.shape[0] * 2 * (obj.Xt.shape[1] // obj.coef.shape[1]) if lifted else 0
    nvar = nx + n_aux + (1 if prog.minimize else 0)

    def pad(M):  # rows over x only -> all variables
        return sp.hstack([sp.csr_matrix(M), sp.csr_matrix((M.shape[0], nvar - nx))])

    rows = []
    if prog.least_norm_bound is not None:  # ‖T x‖ ≤ s, s the last variable
        A = np.zeros((nx + 1, nvar))
        A[0, -1] = -1.0
        A[1:, :nx] = -T
        rows.append((sp.csr_matrix(A), np.zeros(nx + 1), [clarabel.SecondOrderConeT(nx + 1)]))
    eq_A, eq_b, in_A, in_b = _linear_rows(prog.compiled, T)
    for As, bs, kind in ((eq_A, eq_b, clarabel.ZeroConeT),
                         (in_A, in_b, clarabel.NonnegativeConeT)):
        if As:
            M = np.vstack(As)
            rows.append((pad(M), np.concatenate(bs), [kind(M.shape[0])]))
    if lifted:
        rows.append(_lifted_lmi_rows(obj, T, nvar, prog.least_norm_bound))
    elif prog.minimize:
        A, b, c = _cone_rows(obj, T, nvar, prog.least_norm_bound)
        rows.append((sp.csr_matrix(A), b, c))
    for d, bound in prog.hf:
        A, b, c = _cone_rows(d, T, nvar, bound)
        rows.append((sp.csr_matrix(A), b, c))
    rows = [r for r in rows if r[0].shape[0]]
    if not rows:
        return None
    A = sp.vstack([r[0] for r in rows]).tocsc()
    b = np.concatenate([r[1] for r in rows])
    cones = [c for r in rows for c in r[2]]
    q = np.zeros(nvar)
    if prog.minimize:
        q[-1] = 1.0
    return ConicData(sp.csc_matrix((nvar, nvar)), q, A, b, cones)


def _clarabel_run(data: ConicData, solver_options, retry: bool = True):
    """Solve with Clarabel (:func:`lmi_gimc.synthesis.conic.run_clarabel`), retrying with
    safer settings on a numerical failure (``retry``).

    Returns ``(status, z, solve_time, retries, error)``; a bad option is returned at once
    as a :class:`SolverError` (no retries).
    """
    base = {**faer_settings(), **CLARABEL_DEFAULTS, **(solver_options or {})}
    retries = list(_CLARABEL_RETRIES)
    if base.get("direct_solve_method") == "faer":  # qdldl is the first retry
        retries.insert(0, {"direct_solve_method": "qdldl"})
    attempts = [base] + [{**base, **r} for r in retries if retry]
    try:
        run = run_clarabel(data, attempts)
    except SolverError as err:
        return "solver_error", None, 0.0, 0, err
    return run.status, run.x, run.solve_time, run.attempt, run.error


def _beta_of(prog: _Program, z: np.ndarray) -> float:
    if not prog.minimize:
        return math.nan
    if prog.least_norm_bound is not None:
        return float(prog.least_norm_bound)
    v = float(z[-1])
    return math.sqrt(max(v, 0.0)) if prog.objective.kind == "lmi" else v


def _solve_direct(prog: _Program, T: np.ndarray, solver_options, t0: float) -> _Solution:
    data = _clarabel_data(prog, T)
    if data is None:  # nothing to satisfy: θ = 0
        return _Solution(np.zeros(prog.nth), math.nan, "optimal",
                         time.perf_counter() - t0, 0.0, 0)
    t1 = time.perf_counter()
    # the least-norm polish is optional: one attempt (retries cost up to 20 solves)
    status, z, solve_time, retries, error = _clarabel_run(
        data, solver_options, retry=prog.least_norm_bound is None)
    build = (t1 - t0) + max(0.0, (time.perf_counter() - t1) - solve_time)
    ok = status in SOLVED and z is not None
    th = T @ z[:prog.nth] if ok else None
    return _Solution(th, _beta_of(prog, z) if ok else math.nan, status, build, solve_time,
                     retries, error)


def _cvxpy_norm(d: _NormData, x, T: np.ndarray, bound):
    """cvxpy constraints of :func:`_cone_rows` (``bound`` a number or a cvxpy variable)."""
    F = d.X0.shape[0]
    nx = T.shape[1]
    if F == 0:
        return []
    if d.kind == "soc":
        bb, AT = _soc_vectors(d, T)
        q2 = bb.shape[1]
        Abig = AT.transpose(1, 0, 2).reshape(q2 * F, nx)  # rows r·F + f
        X = cp.reshape(Abig @ x + bb.T.reshape(q2 * F), (q2, F), order="C")
        return [cp.SOC(bound * np.ones(F), X, axis=0)]
    M0, Mx, Mt = _lmi_blocks(d, T)
    n = M0.shape[1]
    big = (Mx.transpose(0, 2, 3, 1).reshape(F * n * n, nx) @ x + M0.reshape(F * n * n)
           + cp.multiply(np.tile(Mt.reshape(n * n), F), bound**2 if not isinstance(
               bound, cp.Expression) else bound))
    # one batched PSD constraint over the frequencies: compiles ~50x faster than a list
    return [cp.constraints.PSD(cp.reshape(big, (F, n, n), order="C"))]


def _solve_cvxpy(prog: _Program, T: np.ndarray, solver: str, solver_options,
                 t0: float) -> _Solution:
    x = cp.Variable(T.shape[1])
    obj = cp.Variable()
    bound = obj if prog.least_norm_bound is None else prog.least_norm_bound
    cons = _cvxpy_norm(prog.objective, x, T, bound) if prog.minimize else []
    if prog.least_norm_bound is not None:
        cons.append(cp.norm(T @ x) <= obj)
    eq_A, eq_b, in_A, in_b = _linear_rows(prog.compiled, T)
    cons += [A @ x == b for A, b in zip(eq_A, eq_b, strict=True)]
    cons += [G @ x <= h for G, h in zip(in_A, in_b, strict=True)]
    for d, bound in prog.hf:
        cons += _cvxpy_norm(d, x, T, bound)
    problem = cp.Problem(cp.Minimize(obj if prog.minimize else 0), cons)
    t1 = time.perf_counter()
    status, solve_time, retries, error = _cvxpy_run(problem, solver, solver_options,
                                                    retry=prog.least_norm_bound is None)
    build = (t1 - t0) + max(0.0, (time.perf_counter() - t1) - solve_time)
    ok = status in SOLVED and x.value is not None
    th = T @ np.asarray(x.value, dtype=float) if ok else None
    beta = math.nan
    if ok and prog.minimize and obj.value is not None:
        beta = _beta_of(prog, np.array([float(obj.value)]))
    return _Solution(th, beta, status, build, solve_time, retries, error)


def _cvxpy_run(problem, solver: str, solver_options, retry: bool = True):
    """``(status, solve_time, retries, error)`` of ``problem.solve`` with Clarabel retries
    (``retry``)."""
    base = dict(solver_options or {})
    attempts = [base]
    if retry and str(solver).upper() == "CLARABEL":
        attempts += [{**base, **r} for r in _CLARABEL_RETRIES]
    solve_time, error, status, retries = 0.0, None, "solver_error", 0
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
                problem.solve(solver=solver, **opts)
        except (TypeError, OverflowError, AttributeError) as err:
            # a bad option (cvxpy: "unrecognized solver setting"): no retries
            return "solver_error", solve_time + time.perf_counter() - ts, retries, err
        except (cp.error.SolverError, ValueError) as err:
            error = err
            solve_time += time.perf_counter() - ts
            continue
        stats = problem.solver_stats
        solve_time += (float(stats.solve_time) if stats and stats.solve_time
                       else time.perf_counter() - ts)
        status = str(problem.status)
        if status in SOLVED or status in INFEASIBLE:
            return status, solve_time, retries, None
    return status, solve_time, retries, error


def _solve(prog: _Program, solver: str, solver_options, interface: str) -> _Solution:
    """Build and solve the program (module docstring), preconditioned by θ = T x."""
    t0 = time.perf_counter()
    T = _preconditioner(prog.objective)
    if interface == "direct" and str(solver).upper() == "CLARABEL":
        return _solve_direct(prog, T, solver_options, t0)
    return _solve_cvxpy(prog, T, solver, solver_options, t0)


# ---------------------------------------------------------------------------------------
# one basis: the SOCP on a grid refined until the exact norm meets the grid bound
# ---------------------------------------------------------------------------------------
@dataclass
class _Context:
    """What every solve of one design shares."""

    P: ct.StateSpace
    nmeas: int
    ncon: int
    param: Parametrization
    specs: Sequence
    dense: np.ndarray
    dense_factors: tuple[np.ndarray, np.ndarray, np.ndarray]
    top: float
    dt: float
    tol: float
    max_iter: int
    solver: str
    solver_options: dict[str, Any] | None
    interface: str
    #: exact HinfBound norms per controller (:func:`_bound_norms`), by ``id(K)``
    bound_norms: dict[int, tuple] = field(default_factory=dict)


@dataclass
class _Step:
    """The design over one basis (the last solve of its grid refinement)."""

    basis: Basis
    theta: np.ndarray
    beta: float
    status: str
    Q: ct.StateSpace
    K: ct.StateSpace
    verification: dict[str, Any]
    gamma: float
    dense_max: float
    grid: np.ndarray
    converged: bool
    stop_reason: str
    history: list[dict[str, Any]] = field(default_factory=list)
    build_time: float = 0.0
    solve_time: float = 0.0
    retries: int = 0
    #: (‖θ‖ before, after) when the least-norm polish was kept
    polished: tuple[float, float] | None = None


def _program(ctx: _Context, basis: Basis, compiled, grid: np.ndarray,
             minimize: bool = True) -> _Program:
    r = _responses(ctx.param.closed_loop, basis, grid)
    hf = []
    for c in compiled:
        if c.hf is not None:
            w = _hf_points(c, grid, ctx.dt)
            d = _fixed_norm_data(_responses(_bounded_map(ctx, c), basis, w))
            bound = float(c.hf.bound)
            if isinstance(c.hf, HinfBound):
                bound *= 1 + 0.5 * float(c.hf.rtol)
                d = _without_constant(d, w, bound, c)
            hf.append((d, bound))
    nth = basis.n_functions * ctx.param.blocks.nu * ctx.param.blocks.ny
    return _Program(_norm_data(r), minimize, compiled, hf, nth)


def _without_constant(d: _NormData, w: np.ndarray, bound: float, c: _Compiled) -> _NormData:
    """``d`` of a :class:`HinfBound` without the frequencies where the bounded map does
    not depend on θ (coefficients below 1e-12 of their largest: rounding, e.g. at
    ``T(0) = 1`` for every Q when K0 integrates): a constant cone on its boundary leaves
    the solver no interior. Raises InfeasibleError if such a constant value exceeds the
    bound."""
    F = d.X0.shape[0]
    coef = np.abs(d.Xt).reshape(F, -1).max(axis=1) if d.Xt.size else np.zeros(F)
    const = coef <= 1e-12 * max(float(coef.max(initial=0.0)), 1e-300)
    if not np.any(const):
        return d
    value = (np.linalg.norm(d.X0[const].reshape(int(const.sum()), -1), axis=1)
             if d.kind == "soc" else largest_singular_values(d.X0[const]))
    if np.any(value > bound * (1 + 1e-12)):
        k = int(np.argmax(value))
        raise InfeasibleError(
            f"specification {c.name}: at {w[const][k]:.6g} rad/s the bounded map is "
            f"{value[k]:.6g} for every Q, above its bound {bound:g}", status="infeasible",
            details={"infeasible_specs": [c.name]}, hint="relax the bound")
    keep = ~const
    return _NormData(d.kind, d.X0[keep], d.Xt[keep],
                     None if d.G is None else d.G[keep], None)


def _check_solution(ctx: _Context, basis: Basis, compiled, grid, sol: _Solution, it: int,
                    have_previous: bool) -> None:
    """Raise for an infeasible program, or an unsolved first one."""
    if sol.status in INFEASIBLE:
        names, why = _diagnose(ctx, basis, compiled, grid)
        raise InfeasibleError(
            "the Youla SOCP is infeasible: specification(s) " + ", ".join(names)
            + f" {why}", status=sol.status,
            details={"infeasible_specs": names, "iteration": it},
            hint="relax the named specification, or enlarge the basis")
    if sol.theta is None and not have_previous:
        raise SolverError(
            f"the Youla SOCP was not solved by {ctx.solver}"
            + (f": {sol.error}" if sol.error else ""), status=sol.status,
            details={"error": str(sol.error)} if sol.error else None,
            hint="solver='SCS', a smaller basis or a coarser grid") from sol.error


@dataclass(frozen=True)
class _DenseData:
    """Responses on the dense check grids for one basis: the basis on ``ctx.dense``, and
    per high-frequency specification its grid with ``R``'s factors and the basis."""

    Phi: np.ndarray
    hf: tuple


def _dense_data(ctx: _Context, basis: Basis, compiled) -> _DenseData:
    hf = []
    for c in compiled:
        if c.hf is not None:
            wq = _hf_dense(c.hf, ctx.dense, ctx.dt)
            hf.append((c, wq, _bounded_map(ctx, c).responses(wq),
                       basis.frequency_response(wq)))
    return _DenseData(basis.frequency_response(ctx.dense), tuple(hf))


def _dense_sigma(ctx: _Context, dd: _DenseData, Theta: np.ndarray) -> np.ndarray:
    """σ̄ of the affine closed loop ``T1 + T2 Q T3`` on the dense grid."""
    T1, T2, T3 = ctx.dense_factors
    return largest_singular_values(T1 + T2 @ np.einsum("fk,kij->fij", dd.Phi, Theta) @ T3)


def _hf_violations(ctx: _Context, dd: _DenseData, Theta: np.ndarray) -> bool:
    """Add the dense-grid violations of each high-frequency bound to its own grid;
    True if there are none."""
    ok = True
    for c, wq, (R1, R2, R3), Phi in dd.hf:
        sq = largest_singular_values(R1 + R2 @ np.einsum("fk,kij->fij", Phi, Theta) @ R3)
        # 1e-9 absolute: a bound of 0 is met to rounding
        if isinstance(c.hf, HinfBound):
            level = float(c.hf.bound) * (1 + float(c.hf.rtol))
        else:  # 1e-9 absolute: a bound of 0 is met to rounding
            level = float(c.hf.bound) * (1 + ctx.tol) + 1e-9
        bad = _local_maxima(sq, level, 10)
        if bad.size:
            ok = False
            c.hf_grid = np.unique(np.concatenate([c.hf_grid, wq[bad]]))
    return ok


def _verify(ctx: _Context, basis: Basis, Theta: np.ndarray, sig: np.ndarray):
    """Realise ``Q`` and ``K`` and verify exactly: ``(Q, K, verification, gamma, peak)``;
    ``gamma`` is the larger of the exact norm and the dense-grid maximum (hinf_norm can
    miss an interior peak when its first lower bound is ``‖D‖``)."""
    Q = basis.realize(Theta)
    try:
        K = ctx.param.controller(Q)
        ver = verify_controller(ctx.P, K, ctx.nmeas, ctx.ncon)
    except SystemError_:  # I + Q(∞) D22 singular: no controller, not a design
        K = ctx.param.controller()
        ver = {**verify_controller(ctx.P, K, ctx.nmeas, ctx.ncon), "stable": False,
               "gamma": math.inf, "peak_frequency": math.nan}
    gamma, w_peak = ver["gamma"], ver["peak_frequency"]
    k = int(np.argmax(sig))
    if ver["stable"] and sig[k] > gamma * (1 + 1e-9):
        gamma, w_peak = float(sig[k]), float(ctx.dense[k])
    return Q, K, ver, gamma, w_peak


def _peak_points(w_peak: float, top: float) -> np.ndarray:
    if not (math.isfinite(w_peak) and w_peak > 0):
        return np.zeros(0)
    p = w_peak * np.array([1.0, 0.99, 1.01, 0.999, 1.001])
    return p[p <= top]


def _solve_on_basis(ctx: _Context, basis: Basis, grid: np.ndarray,
                    futile_above: float = math.inf) -> _Step:
    """The SOCP over ``basis``, its grid refined until the exact norm is within ``tol``
    of the grid bound (or ``max_iter`` solves, or a grid bound of at least
    ``futile_above``: no design over the basis can then do better, refined or not).

    Each solve is checked first on the dense grid (σ̄ of the affine closed loop, cheap);
    only a solution that passes there is realised and verified exactly, and a miss of the
    exact check adds the exact peak to the grid.
    """
    compiled = [_compile_spec(s, i, ctx.param, basis, ctx.dt)
                for i, s in enumerate(ctx.specs)]
    dd = _dense_data(ctx, basis, compiled)
    b = ctx.param.blocks
    step: _Step | None = None
    totals, history, pending = [0.0, 0.0, 0], [], None
    reason = "max_iter reached"
    for it in range(1, int(ctx.max_iter) + 1):
        sol = _solve(_program(ctx, basis, compiled, grid), ctx.solver, ctx.solver_options,
                     ctx.interface)
        totals = [totals[0] + sol.build_time, totals[1] + sol.solve_time,
                  totals[2] + sol.retries]
        _check_solution(ctx, basis, compiled, grid, sol, it, pending is not None)
        if sol.theta is None:
            reason = f"solver failed on the refined grid (status {sol.status})"
            break
        Theta = sol.theta.reshape(basis.n_functions, b.nu, b.ny)
        sig = _dense_sigma(ctx, dd, Theta)
        level = sol.beta * (1 + ctx.tol)
        hf_ok = _hf_violations(ctx, dd, Theta)
        pending = (sol, Theta, sig, grid)
        history.append({"iteration": it, "grid_size": int(grid.size),
                        "grid_bound": float(sol.beta), "dense_max": float(sig.max()),
                        "status": sol.status})
        pts = ctx.dense[_local_maxima(sig, level, 10)]
        if not pts.size:
            step = _step_of(ctx, basis, pending, history)
            if step.gamma <= level and hf_ok:
                hf_ok, grown = _exact_bounds(ctx, compiled, step.K, history[-1])
                if hf_ok:
                    step.converged, step.stop_reason = True, "converged"
                    break
                if not grown:
                    reason = ("HinfBound missed at its own grid points: "
                              + ", ".join(history[-1]["bound_misses"]))
                    break
            pts = _peak_points(history[-1]["peak_frequency"], ctx.top)
        if sol.beta >= futile_above:  # refining cannot make this basis worth it
            reason = FUTILE
            break
        grown = _merge(grid, pts)
        if grown.size == grid.size and hf_ok:
            reason = "no new grid point (peak already on the grid)"
            break
        grid = grown
    if step is None or step.theta is not pending[0].theta:
        step = _step_of(ctx, basis, pending, history)
    if not step.converged:
        step.stop_reason = reason
    step.build_time, step.solve_time, step.retries = totals
    return step


def _bound_norms(ctx: _Context, K) -> list[tuple[int, Any, float, float, bool]]:
    """``(index, spec, exact norm, peak frequency, met)`` of every :class:`HinfBound`
    with ``K`` (norm ``inf``: its loop is unstable); verified once per controller."""
    cached = ctx.bound_norms.get(id(K))
    if cached is not None and cached[0] is K:
        return cached[1]
    out = []
    for i, spec in enumerate(ctx.specs):
        if isinstance(spec, HinfBound):
            v = verify_controller(spec.plant, K, ctx.nmeas, ctx.ncon)
            norm = float(v["gamma"]) if v["stable"] else math.inf
            met = bool(norm <= float(spec.bound) * (1 + float(spec.rtol)))
            out.append((i, spec, norm, float(v["peak_frequency"]), met))
    ctx.bound_norms[id(K)] = (K, out)  # K kept alive: its id is not reused
    return out


def _bound_misses(ctx: _Context, K) -> list[tuple[Any, float, float]]:
    """``(spec, exact norm, peak frequency)`` of every :class:`HinfBound` that ``K``
    misses."""
    return [(s, n, w) for _, s, n, w, met in _bound_norms(ctx, K) if not met]


def _exact_bounds(ctx: _Context, compiled, K, record: dict) -> tuple[bool, bool]:
    """``(met, grown)``: are the :class:`HinfBound` specifications met exactly with
    ``K``, and did a miss add a new point (its peak) to its bound's own grid? ``record``
    gets the misses."""
    misses = [(i, s, n, w) for i, s, n, w, met in _bound_norms(ctx, K) if not met]
    grown = False
    for _, spec, _, w in misses:
        c = next(c for c in compiled if c.hf is spec)
        new = np.unique(np.concatenate([c.hf_grid, _peak_points(w, ctx.top)]))
        grown = grown or new.size > c.hf_grid.size
        c.hf_grid = new
    if misses:
        record["bound_misses"] = {_spec_name(s, i): n for i, s, n, _ in misses}
    return not misses, grown


def _step_of(ctx: _Context, basis: Basis, pending, history) -> _Step:
    """Verify the pending solution exactly and record it as the step's design."""
    sol, Theta, sig, grid = pending
    Q, K, ver, gamma, w_peak = _verify(ctx, basis, Theta, sig)
    history[-1].update(gamma_exact=float(gamma), peak_frequency=float(w_peak))
    return _Step(basis, sol.theta, sol.beta, sol.status, Q, K, ver, gamma, float(sig.max()),
                 grid, False, "", history)


def _diagnose(ctx: _Context, basis: Basis, compiled, grid):
    """Names of the specifications responsible for infeasibility."""
    def feasible(subset):
        if not subset:
            return True
        prog = _program(ctx, basis, subset, grid, minimize=False)
        return _solve(prog, ctx.solver, ctx.solver_options, ctx.interface).status \
            in SOLVED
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


def _hf_points(c: _Compiled, grid: np.ndarray, dt: float) -> np.ndarray:
    wmin = float(c.hf.omega_min)
    top = math.inf if dt == 0 else math.pi / dt
    w = np.concatenate([grid[(grid >= wmin) & (grid <= top)], [wmin, top], c.hf_grid])
    return np.unique(w)


def _hf_dense(spec: HighFrequencyGain | HinfBound, dense: np.ndarray,
              dt: float) -> np.ndarray:
    if isinstance(spec, HinfBound):
        lo, hi = math.log10(dense.min()), math.log10(dense.max())
        w = np.logspace(lo, hi, int(spec.dense_points * (hi - lo)) + 2)
        return np.concatenate([[0.0], w])
    wmin = float(spec.omega_min)
    top = dense.max() * 100 if dt == 0 else math.pi / dt
    start = max(wmin, 1e-12 * top)
    decades = max(math.log10(top / start), 1.0)
    w = np.logspace(math.log10(start), math.log10(top), int(spec.dense_points * decades) + 2)
    return np.unique(np.concatenate([[wmin], w]))


# ---------------------------------------------------------------------------------------
# the basis: chosen from the problem and grown
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BasisSearch:
    """How the basis of a Youla design was chosen.

    Attributes
    ----------
    kind : {"gobf", "laguerre", "given"}
        Automatic generalised orthonormal basis on the problem's poles, automatic Laguerre
        basis, or the caller's basis.
    basis : Basis
        The basis of the delivered design.
    n_functions : int
        Its number of functions (including the constant).
    poles : numpy.ndarray
        Its poles.
    sizes, gammas, grid_bounds : tuple
        Per growth step: number of functions, exact norm of the step's design, its grid
        bound (a lower bound over that basis only).
    central_gamma : float
        Exact norm of the central controller's closed loop (``Q = 0``).
    stop_reason : str
        Why the growth stopped.
    tol : float
        The relative improvement below which the growth stops.
    """

    kind: str
    basis: Basis
    n_functions: int
    poles: np.ndarray
    sizes: tuple[int, ...]
    gammas: tuple[float, ...]
    grid_bounds: tuple[float, ...]
    central_gamma: float
    stop_reason: str
    tol: float


def problem_poles(param: Parametrization, P) -> np.ndarray:
    """The pole set of the automatic basis: the distinct (1 % apart) stable poles of the
    central closed loop and the stable images of the poles of ``P`` (plant and weights;
    discrete poles faster than Nyquist become one pole at ``z = 0``)."""
    P = as_statespace(P, name="P")
    dt = sample_time(P)
    A = ss_matrices(P)[0]
    plant = np.linalg.eigvals(A) if A.size else np.zeros(0, complex)
    p = np.concatenate([stable_image(param.central_poles, dt), stable_image(plant, dt)])
    mags = pole_magnitudes(p, dt)
    if dt:
        keep = np.isfinite(mags) & (mags < math.pi / dt * (1 - 1e-9))
        p = np.concatenate([_undamped_as_real(p[keep], dt),
                            np.zeros(int(np.sum(~keep)), complex)[:1]])
    return distinct_poles(p, 1e-2, dt)


def _undamped_as_real(z: np.ndarray, dt: float) -> np.ndarray:
    """Discrete complex poles of damping ratio below 1e-3 (``s = log(z)/dt``) as real
    poles of the same magnitude ``exp(−|s| dt)``: such pairs are typically a repeated
    real pole near ``z = 1`` split by rounding, and their basis section's Gramian is too
    ill-conditioned to balance."""
    with np.errstate(divide="ignore", invalid="ignore"):
        sc = np.log(z) / dt
    light = (np.abs(z.imag) > 0) & (np.abs(sc.real) < 1e-3 * np.abs(sc))
    return np.where(light, np.exp(-np.abs(sc) * dt).astype(complex), z)


def basis_sequence(kind: str, param: Parametrization, P):
    """The growing sequence (a generator) of automatic bases of ``kind``.

    ``"gobf"``: step k is :class:`~lmi_gimc.bases.OrthonormalBasis` on
    :func:`problem_poles` repeated k + 1 times and the k real poles
    ``ω_max·EXTENSION_RATIO^j`` (j = 1…k, below Nyquist in discrete time). ``"laguerre"``:
    one real pole at the geometric mean of the pole magnitudes, orders 4, 8, 16, …
    """
    dt = sample_time(as_statespace(P, name="P"))
    base = problem_poles(param, P)
    mags = pole_magnitudes(base, dt)
    mags = mags[np.isfinite(mags) & (mags > 0)]
    lo, hi = (float(mags.min()), float(mags.max())) if mags.size else (1.0, 1.0)
    if base.size == 0:
        base = real_poles_at([1.0], dt)
    if kind == "laguerre":
        a = math.sqrt(lo * hi)
        order = 4
        while True:
            yield (Laguerre(a, order) if dt == 0 else
                   OrthonormalBasis(real_poles_at([a], dt).repeat(order), dt=dt))
            order *= 2
    k = 0
    while True:
        ext = hi * EXTENSION_RATIO ** np.arange(1, k + 1)
        if dt:
            ext = ext[ext < math.pi / dt]
        yield OrthonormalBasis(np.concatenate([np.tile(base, k + 1), real_poles_at(ext, dt)]),
                               dt=dt)
        k += 1


def _central_step(ctx: _Context) -> float:
    """Exact norm of the central closed loop (``Q = 0``)."""
    v = verify_controller(ctx.P, ctx.param.controller(), ctx.nmeas, ctx.ncon)
    return v["gamma"] if v["stable"] else math.inf


def _over_time(time_limit: float | None, started: float, last: float, sizes: list[int],
               n_next: int) -> str:
    """Why the next basis step would end past ``time_limit`` (``""`` if it would not): a
    step's solves cost at least the square of its size relative to the last one's."""
    if time_limit is None or not sizes:
        return ""
    elapsed = time.perf_counter() - started
    predicted = last * (n_next / sizes[-1]) ** 2
    if elapsed + predicted <= time_limit:
        return ""
    return (f"time limit ({time_limit:g} s): {elapsed:.1f} s spent, the step to {n_next} "
            f"functions would take about {predicted:.1f} s more")


def _grow(ctx: _Context, kind: str, basis_tol: float, grid: np.ndarray,
          max_variables: int, time_limit: float | None) -> tuple[_Step, BasisSearch]:
    """Solve over a growing basis until the exact norm stops improving (or the next step
    would pass the size or the time limit)."""
    started = time.perf_counter()
    nuny = ctx.param.blocks.nu * ctx.param.blocks.ny
    central = _central_step(ctx)
    best: _Step | None = None
    sizes, gammas, bounds = [], [], []
    reason = "size limit"
    previous, last = central, 0.0
    for basis in basis_sequence(kind, ctx.param, ctx.P):
        if best is not None and basis.n_functions * nuny > max_variables:
            reason = f"size limit ({max_variables} coefficients)"
            break
        reason = _over_time(time_limit, started, last, sizes, basis.n_functions)
        if reason:
            break
        t_step = time.perf_counter()
        futile = math.inf if best is None else previous * (1 - FUTILE_SHARE * basis_tol)
        step = _solve_on_basis(ctx, basis, grid, futile)
        last = time.perf_counter() - t_step
        sizes.append(basis.n_functions)
        gammas.append(step.gamma)
        bounds.append(step.beta)
        grid = step.grid
        improved = step.gamma < previous * (1 - basis_tol)
        if best is None or _better(ctx, step, best):
            best = step
        if _has_bounds(ctx) and _bound_misses(ctx, best.K):
            improved = True  # a larger basis may meet the bounds
        if not improved:
            reason = _no_improvement(sizes, basis_tol, step.stop_reason == FUTILE)
            break
        previous = step.gamma
    if reason.startswith("time limit"):
        warnings.warn(f"Youla basis growth stopped at {sizes[-1]} functions, exact norm "
                      f"{gammas[-1]:.6g} still improving by more than {basis_tol:g}: "
                      f"{reason}; pass a larger time_limit (or None)", RuntimeWarning,
                      stacklevel=4)
    if not ctx.specs and central < best.gamma * (1 - 1e-9):
        best = _zero_step(ctx, best)  # Q = 0 is in the search space: never worse
        reason += "; the central controller (Q = 0) is better than every step"
    search = BasisSearch(kind, best.basis, best.basis.n_functions, best.basis.poles,
                         tuple(sizes), tuple(gammas), tuple(bounds), central, reason,
                         basis_tol)
    return best, search


def _has_bounds(ctx: _Context) -> bool:
    return any(isinstance(s, HinfBound) for s in ctx.specs)


def _better(ctx: _Context, step: _Step, best: _Step) -> bool:
    """Is ``step`` a better design than ``best``? With :class:`HinfBound` specifications
    a step that meets them beats one that misses them; otherwise the lower exact norm."""
    if _has_bounds(ctx):
        meets, best_meets = not _bound_misses(ctx, step.K), not _bound_misses(ctx, best.K)
        if meets != best_meets:
            return meets
    return step.gamma < best.gamma


def _no_improvement(sizes: list[int], basis_tol: float, futile: bool) -> str:
    """The stop reason of a growth whose last step did not improve enough."""
    before = f"{sizes[-2]} functions" if len(sizes) > 1 else "the central controller"
    if futile:
        return (f"the grid bound of {sizes[-1]} functions leaves less than "
                f"{FUTILE_SHARE * basis_tol:g} (relative) to gain over {before}")
    return (f"the exact norm improved by less than {basis_tol:g} (relative) from {before} "
            f"to {sizes[-1]} functions")


def _zero_step(ctx: _Context, step: _Step) -> _Step:
    """The central controller (θ = 0) as a design over ``step``'s basis and grid; its grid
    bound stays that of the basis (θ = 0 is in its span)."""
    b = ctx.param.blocks
    theta = np.zeros(step.basis.n_functions * b.nu * b.ny)
    Q = statespace(np.zeros((0, 0)), np.zeros((0, b.ny)), np.zeros((b.nu, 0)),
                   np.zeros((b.nu, b.ny)), b.dt)
    K = ctx.param.controller()
    ver = verify_controller(ctx.P, K, ctx.nmeas, ctx.ncon)
    # T1: the loop with Q = 0
    dense_max = float(largest_singular_values(ctx.dense_factors[0]).max())
    return _Step(step.basis, theta, step.beta, step.status, Q, K, ver, ver["gamma"],
                 dense_max, step.grid, ver["gamma"] <= step.beta * (1 + ctx.tol),
                 step.stop_reason, step.history, step.build_time, step.solve_time,
                 step.retries)


# ---------------------------------------------------------------------------------------
# the method
# ---------------------------------------------------------------------------------------
def _search(ctx: _Context, kind: str, basis, basis_tol: float, grid: np.ndarray,
            max_variables: int, time_limit: float | None) -> tuple[_Step, BasisSearch]:
    """The design over the given basis, or over the automatic one grown."""
    if kind != "given":
        return _grow(ctx, kind, basis_tol, grid, max_variables, time_limit)
    step = _solve_on_basis(ctx, basis, grid)
    return step, BasisSearch("given", basis, basis.n_functions, basis.poles,
                             (basis.n_functions,), (step.gamma,), (step.beta,),
                             _central_step(ctx), "the basis was given", basis_tol)


def _check_options(tol, basis_tol, max_iter, interface, max_variables, time_limit) -> None:
    if not (0 < tol < 1):
        raise ProblemError(f"tol must be in (0, 1), got {tol}", key="tol")
    if not (0 < basis_tol < 1):
        raise ProblemError(f"basis_tol must be in (0, 1), got {basis_tol}", key="basis_tol")
    if interface not in ("direct", "cvxpy"):
        raise ProblemError(f"interface must be 'direct' or 'cvxpy', got {interface!r}",
                           key="interface")
    if int(max_iter) < 1:
        raise ProblemError(f"max_iter must be >= 1, got {max_iter}", key="max_iter")
    if int(max_variables) < 1:
        raise ProblemError(f"max_variables must be >= 1, got {max_variables}",
                           key="max_variables")
    if time_limit is not None and (isinstance(time_limit, bool) or not (
            isinstance(time_limit, (int, float)) and time_limit > 0)):
        raise ProblemError(f"time_limit must be a positive number of seconds or None, got "
                           f"{time_limit!r}", key="time_limit")


def _basis_kind(basis, dt: float) -> str:
    if basis is None:
        return "gobf"
    if isinstance(basis, str):
        if basis not in ("gobf", "laguerre"):
            raise ProblemError(f"basis must be a Basis, 'gobf' or 'laguerre', got {basis!r}",
                               key="basis")
        return basis
    if not isinstance(basis, Basis):
        raise SystemError_(f"basis must be a lmi_gimc.bases.Basis, got {type(basis).__name__}")
    if basis.dt != dt:
        raise SystemError_(
            f"basis time base dt={basis.dt} does not match the plant's dt={dt} "
            "(use FIR/DiscreteLaguerre with the plant's dt for a discrete plant)")
    return "given"


def _context(Ps, nmeas, ncon, param, specs, grid0, n_grid, basis, tol, max_iter, solver,
             solver_options, interface) -> tuple[_Context, np.ndarray]:
    """The shared context and the initial grid (with ω = 0 and ∞ / Nyquist)."""
    dt = sample_time(Ps)
    poles = param.central_poles
    ref = default_grid(Ps, basis if isinstance(basis, Basis) else None, n_grid, poles=poles)
    g = ref if grid0 is None else _check_grid(grid0, dt)
    top = math.inf if dt == 0 else math.pi / dt
    grid = np.unique(np.concatenate([g, [0.0, top]]))
    finite = grid[np.isfinite(grid) & (grid > 0)]
    lo, hi = min(ref[0], finite.min()), max(ref[-1], finite.max())
    # dense grid for locating violations between grid points: 10 points per grid point,
    # 2000 to 4000, a decade beyond the grid at each end
    dense = np.logspace(math.log10(lo) - 1, math.log10(hi) + 1,
                        int(np.clip(10 * finite.size, 2000, 4000)))
    if dt:
        dense = dense[dense < top]
    ctx = _Context(Ps, nmeas, ncon, param, list(specs), dense,
                   param.closed_loop.responses(dense), top, dt, tol, max_iter, solver,
                   solver_options, interface)
    return ctx, grid


def _reduced(ctx: _Context, step: _Step, minimal_tol: float):
    """``(Q, K, verification)`` with ``Q`` minimal if that does not move the exact norm
    by more than 1e-3·tol of the grid bound (else the exact basis realisation)."""
    Q, K, ver = step.Q, step.K, step.verification
    if not Q.nstates or not is_stable(Q):
        return Q, K, ver
    Qr = minimal_realization(Q, minimal_tol)
    if Qr.nstates < Q.nstates:
        Kr = ctx.param.controller(Qr)
        ver_r = verify_controller(ctx.P, Kr, ctx.nmeas, ctx.ncon)
        if ver_r["stable"] and ver_r["gamma"] <= step.gamma + 1e-3 * ctx.tol * step.beta \
                and (_bound_misses(ctx, step.K) or not _bound_misses(ctx, Kr)):
            return Qr, Kr, ver_r
    return Q, K, ver


def _info(ctx: _Context, step: _Step, search: BasisSearch, Q, lower) -> dict[str, Any]:
    b = ctx.param.blocks
    return {
        "status": step.status,
        "solver": ctx.solver,
        "solver_retries": step.retries,
        "compile_time": step.build_time,
        "solve_time": step.solve_time,
        "iterations": len(step.history),
        "grid_size": int(step.grid.size),
        "grid_bound": float(step.beta),
        "converged": step.converged,
        "stop_reason": step.stop_reason,
        "history": step.history,
        "tol": ctx.tol,
        "central": ctx.param.central,
        "central_regularization": ctx.param.regularization,
        "central_gamma": search.central_gamma,
        "basis": repr(step.basis),
        "basis_kind": search.kind,
        "n_functions": int(step.basis.n_functions),
        "basis_stop_reason": search.stop_reason,
        "basis_search": search,
        "lower_bound": lower[0],
        "lower_bound_frequency": lower[1],
        "lower_bound_kind": "pointwise (Parrott) bound over all stabilising controllers",
        "grid_bound_kind": "lower bound over this basis only (not over all controllers)",
        "n_theta": int(step.theta.size),
        "theta_norm": float(np.linalg.norm(step.theta)),
        "polished": step.polished is not None,
        "q_order": int(Q.nstates),
        "q_order_basis": int(step.Q.nstates),
        "specs": [_spec_name(s, i) for i, s in enumerate(ctx.specs)],
        "nu_ny": (b.nu, b.ny),
    }


def _bound_report(ctx: _Context, K) -> dict[str, dict[str, Any]]:
    """Per :class:`HinfBound`: its bound, the exact norm with ``K`` and whether it is met."""
    return {_spec_name(s, i): {"bound": float(s.bound), "norm": n, "met": met}
            for i, s, n, _, met in _bound_norms(ctx, K)}


def _polish(ctx: _Context, step: _Step) -> _Step:
    """The least-norm coefficients within :data:`POLISH_TOL` of the grid bound.

    The optimal face of the SOCP can be flat in directions that barely act on the closed
    loop (a singular problem: ``D12 = 0``), where the interior-point solution has
    needlessly large coefficients (controller gains of 1e6 and more). Minimising ``‖θ‖₂``
    (the H2 norm of ``Q`` in the orthonormal basis) with ``σ̄ ≤ β(1 + POLISH_TOL)`` on the
    grid picks the smallest ``Q`` of the nearly optimal ones; its dense-grid peaks above
    ``β(1 + tol)`` join the grid for another solve (:data:`POLISH_SOLVES` in all). Kept if its
    exact norm still meets ``β(1 + tol)`` (or is no worse than the unpolished design's).
    """
    compiled = [_compile_spec(s, i, ctx.param, step.basis, ctx.dt)
                for i, s in enumerate(ctx.specs)]
    dd = _dense_data(ctx, step.basis, compiled)
    grid, b = step.grid, ctx.param.blocks
    bound = step.beta * (1 + POLISH_TOL)
    spent = [0.0, 0.0, 0]  # build and solve time, retries of the polish's solves
    for _ in range(POLISH_SOLVES):
        base = _program(ctx, step.basis, compiled, grid)
        prog = _Program(base.objective, True, base.compiled, base.hf, base.nth, bound)
        sol = _solve(prog, ctx.solver, ctx.solver_options, ctx.interface)
        spent = [spent[0] + sol.build_time, spent[1] + sol.solve_time, spent[2] + sol.retries]
        if sol.theta is None:
            return step
        Theta = sol.theta.reshape(step.basis.n_functions, b.nu, b.ny)
        sig = _dense_sigma(ctx, dd, Theta)
        # σ̄ pressed to the bound at many grid points can pass β(1 + tol) between them
        peaks = ctx.dense[_local_maxima(sig, step.beta * (1 + ctx.tol), 10)]
        if not peaks.size:
            break
        grid = _merge(grid, peaks)
    if not _hf_violations(ctx, dd, Theta):
        return step
    Q, K, ver, gamma, _ = _verify(ctx, step.basis, Theta, sig)
    if not (ver["stable"] and (gamma <= step.beta * (1 + ctx.tol) or gamma <= step.gamma)):
        return step
    misses = _bound_misses(ctx, K)
    if misses and not _bound_misses(ctx, step.K):
        return step
    converged = gamma <= step.beta * (1 + ctx.tol) and not misses
    polished = _Step(step.basis, sol.theta, step.beta, step.status, Q, K, ver, gamma,
                     float(sig.max()), step.grid, converged,
                     step.stop_reason, step.history, step.build_time + spent[0],
                     step.solve_time + spent[1], step.retries + spent[2])
    polished.polished = float(np.linalg.norm(step.theta)), float(np.linalg.norm(sol.theta))
    return polished


def _dense_max(ctx: _Context, Q: ct.StateSpace) -> float:
    """Largest σ̄ of ``T1 + T2 Q T3`` on the dense grid, from ``Q``'s realisation."""
    T1, T2, T3 = ctx.dense_factors
    return float(largest_singular_values(T1 + T2 @ _response(Q, ctx.dense) @ T3).max())


def _deliver(ctx: _Context, step: _Step, search: BasisSearch, minimal_tol: float) -> Design:
    if ctx.param.regularization > 0:  # singular: flat optimal faces, large coefficients
        step = _polish(ctx, step)
    Q, K, ver = _reduced(ctx, step, minimal_tol)
    lower = pointwise_lower_bound(ctx.param, ctx.dense)
    if not step.converged:
        warnings.warn(
            f"Youla grid refinement stopped ({step.stop_reason}) after "
            f"{len(step.history)} iteration(s) with exact norm {step.gamma:.6g} vs grid "
            f"bound {step.beta:.6g} (tol {ctx.tol:g}); the reported gamma is the exact norm",
            RuntimeWarning, stacklevel=3)
    b = ctx.param.blocks
    R = ctx.param.youla_map.realize(Q)
    certificate = {"Q": Q, "Q0": ctx.param.Q0, "R": minimal_realization(R, minimal_tol),
                   "theta": step.theta.reshape(step.basis.n_functions, b.nu, b.ny),
                   "basis": step.basis, "grid": step.grid, "grid_bound": float(step.beta),
                   "parametrization": ctx.param}
    design = Design.from_controller(
        "youla", ctx.P, ctx.nmeas, ctx.ncon, K, gamma_opt=step.beta,
        gamma_opt_accuracy=None, gamma_target=step.beta * (1 + ctx.tol),
        info=_info(ctx, step, search, Q, lower), certificate=certificate, verification=ver)
    # the best exact norm over this basis lies in [grid bound, delivered exact norm]
    design.gamma_opt_accuracy = max(0.0, design.gamma - step.beta)
    dense_max = step.dense_max if Q is step.Q else _dense_max(ctx, Q)
    design.info["dense_grid_max"] = dense_max
    design.info["bounds"] = _bound_report(ctx, K)
    if dense_max > design.gamma * (1 + 1e-9):
        warnings.warn(
            f"hinf_norm reported {design.gamma:.9g} but the closed loop reaches "
            f"{dense_max:.9g} on a dense frequency grid: the exact-norm computation missed "
            "a peak; rely on info['dense_grid_max']", RuntimeWarning, stacklevel=3)
    return design


def hinfsyn_youla(P, nmeas: int, ncon: int, *, basis: Basis | str | None = None,
                  central="h2", grid=None, specs: Sequence[_Spec] = (), tol: float = 1e-3,
                  basis_tol: float = DEFAULT_BASIS_TOL, max_variables: int = MAX_VARIABLES,
                  max_iter: int = 20, n_grid: int | None = None, solver: str = "CLARABEL",
                  solver_options: dict[str, Any] | None = None, minimal_tol: float = 1e-12,
                  interface: str = "direct",
                  time_limit: float | None = DEFAULT_TIME_LIMIT) -> Design:
    """H∞ design of the Youla parameter over a stable basis, by SOCP on a refined grid.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (inputs ``[w; u]``, outputs ``[z; y]``), continuous or discrete,
        stabilisable by ``u`` and detectable from ``y``; unstable plants, poles at
        ``s = 0`` and integrator-like weights included.
    nmeas, ncon : int
        Number of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    basis : None, "gobf", "laguerre" or Basis
        Automatic bases grown until the exact norm improves by less than ``basis_tol``
        (``None`` = ``"gobf"``; module docstring), or exactly the given basis (with the
        plant's time base). ``Q = Σ_k Θ_k φ_k``, ``Θ_k`` real ``ncon × nmeas``.
    central : "h2", "zero" or a controller
        The central controller ``Q = 0`` (module docstring).
    grid, n_grid
        Initial frequencies (rad/s), default :func:`default_grid` of ``n_grid`` points
        (:data:`DEFAULT_GRID_POINTS`; :data:`DEFAULT_GRID_POINTS_MATRIX` if nz, nw > 1).
    specs, tol
        Specifications (module docstring); the grid refinement stops when the exact norm
        is at most ``grid_bound·(1 + tol)``.
    basis_tol, max_variables
        Growth of an automatic basis: relative improvement below which it stops, and the
        largest number of coefficients θ.
    time_limit : float or None
        Seconds for the growth of an automatic basis (default
        :data:`DEFAULT_TIME_LIMIT`): no step starts that would end past it (a step costs
        at least the square of its size relative to the last one's); the first step
        always runs. A stop while the norm still improves warns (RuntimeWarning).
        ``None``: no limit.
    max_iter : int
        Solves per basis (unmet tolerance: RuntimeWarning, ``info["converged"] = False``).
    solver, solver_options, interface, minimal_tol
        Clarabel directly (``"direct"``) or any cvxpy solver (``"cvxpy"``), its options
        (the direct interface starts from :data:`CLARABEL_DEFAULTS`, which they
        override); the Hankel tolerance of :func:`minimal_realization` on ``Q`` (kept if
        harmless).

    Returns
    -------
    Design
        ``controller`` ``K = lft(J, Q0 + Q)``; ``gamma`` the exact H∞ norm of
        ``lft(P, K)``; ``gamma_opt`` the grid bound β (a lower bound over the delivered
        basis only), ``gamma_opt_accuracy = gamma − β``, ``gamma_target = β(1 + tol)``.
        ``info``: ``lower_bound`` (over all stabilising controllers,
        :func:`pointwise_lower_bound`), ``central``, ``central_gamma``, ``basis_search``
        (:class:`BasisSearch`), ``basis``, ``n_functions``, ``basis_stop_reason``,
        ``iterations``, ``grid_size``, ``converged``, ``history``, timings.
        ``certificate``: ``Q``, ``Q0``, ``R`` (``K (I − P22 K)^{-1}``, reduced), ``theta``,
        ``basis``, ``grid``, ``grid_bound``, ``parametrization``.

    Raises
    ------
    LinearSystemError (``central="zero"`` for an unstable ``P``, a non-stabilising given
    central controller, a basis with another time base), ProblemError (bad grid, option or
    specification), InfeasibleError (specifications that cannot be met, named),
    SolverError (solver failure, or no stabilising central controller).
    """
    Ps = as_statespace(P, name="P")
    pb = partition(Ps, nmeas, ncon)
    if n_grid is None:
        n_grid = DEFAULT_GRID_POINTS if min(pb.nz, pb.nw) == 1 else DEFAULT_GRID_POINTS_MATRIX
    _check_options(tol, basis_tol, max_iter, interface, max_variables, time_limit)
    kind = _basis_kind(basis, sample_time(Ps))
    param = parametrize(Ps, nmeas, ncon, central)
    ctx, grid0 = _context(Ps, nmeas, ncon, param, specs, grid, n_grid, basis, tol,
                          max_iter, solver, solver_options, interface)
    step, search = _search(ctx, kind, basis, basis_tol, grid0, max_variables,
                           time_limit)
    return _deliver(ctx, step, search, minimal_tol)
