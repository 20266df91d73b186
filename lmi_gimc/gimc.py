"""The GIMC loop: assembly, closed-loop maps at nominal and perturbed plants, robustness.

Sign convention (derived in :mod:`lmi_gimc.formulation`)::

    u = K0 (r − y) − Q f,     f = M̃ y − Ñ u,     y = G u + d

with ``G_N = M̃^{-1} Ñ`` the left coprime factors of :mod:`lmi_gimc.coprime`: ``M̃ = I``,
``Ñ = G_N`` (``f = y − G_N u``) for a stable ``G_N``, an observer residual for an unstable
one. With ``G = G_N`` the residual is ``f = M̃ d`` and, for a stable ``G_N``,

    T_yr = K0 G_N S0          (independent of Q)
    T_yd = S0 (1 − G_N Q)
    T_ur = K0 S0,   T_ud = −S0 (K0 + Q)
    T    = S0 G_N (K0 + Q)    (the map seen by a multiplicative uncertainty)

with ``S0 = (I + G_N K0)^{-1}`` (SISO formulas; the realisation below is MIMO). For any
``G_N``, ``T_yd = S0 (I − G_N Q M̃)`` (SISO: ``S0 (1 − Ñ Q)``) and ``T_yr`` is again
independent of Q.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import control as ct
import numpy as np
import scipy.linalg as sla

from .bases import fastest_pole
from .coprime import k0_injection, left_coprime
from .errors import SystemError_
from .norms import hinf_norm, largest_singular_values
from .serialize import json_number
from .systems import (
    as_statespace,
    frequency_response,
    is_continuous,
    is_stable,
    lft,
    sample_time,
    ss_matrices,
    statespace,
)

__all__ = [
    "GimcLoop",
    "gimc_closed_loop",
    "gimc_controller",
    "gimc_blocks",
    "sampled_residual_generator",
    "connect_gimc",
    "feedback_loop",
    "robust_stability",
    "RobustStability",
    "disturbance_rejection_db",
    "Implementability",
    "implementability",
    "NYQUIST_FACTOR",
    "json_number",
]


def gimc_closed_loop(G, G_N, K0, Q=None, *, k0_coprime: bool = False) -> ct.StateSpace:
    """Closed loop of the GIMC controller on plant ``G``.

    Inputs ``[r (ny); d (ny); d_u (nu)]`` (reference, output disturbance, input
    disturbance: ``y = G (u + d_u) + d``), outputs
    ``[y (ny); u (nu); f (ny)]`` (plant output, control, residual). ``Q=None`` gives the
    plain loop with K0 alone. The realisation keeps the states of G, K0, the internal model
    G_N (an observer for an unstable G_N, :func:`lmi_gimc.coprime.left_coprime`) and Q, so
    its eigenvalues decide *internal* stability of the implementation. ``k0_coprime``
    implements K0 from its coprime factors, ``Ṽ u = Ũ e − Q f``
    (:func:`lmi_gimc.coprime.k0_injection`).
    """
    Gs, Ns, Ks = (as_statespace(X, name=nm) for X, nm in ((G, "G"), (G_N, "G_N"), (K0, "K0")))
    ny, nu = Ns.noutputs, Ns.ninputs
    if Gs.noutputs != ny or Gs.ninputs != nu:
        raise SystemError_(f"G is {Gs.noutputs}x{Gs.ninputs}; G_N is {ny}x{nu}")
    if Ks.ninputs != ny or Ks.noutputs != nu:
        raise SystemError_(f"K0 is {Ks.noutputs}x{Ks.ninputs}; expected {nu}x{ny}")
    factors = left_coprime(Ns)
    Ag, Bg, Cg, Dg = ss_matrices(Gs)
    Ak, Bk, Ck, Dk = ss_matrices(Ks)
    Am, Bm, Cm, Dm = ss_matrices(Ns)
    k0 = left_coprime(Ks) if k0_coprime else None
    Aq, Bq, Cq, Dq = _q_on_raw_residual(Q, ny, nu, factors.H, k0)
    ng, nk, nm, nq = Ag.shape[0], Ak.shape[0], Am.shape[0], Aq.shape[0]
    n = ng + nk + nm + nq
    ig, ik, im, iq = (slice(0, ng), slice(ng, ng + nk), slice(ng + nk, ng + nk + nm),
                      slice(ng + nk + nm, n))
    # Algebraic part: unknowns s = [u; y]
    #   (I − Dq Dm) u + (Dk + Dq) y = Ck xk − Cq xq + Dq Cm xm + Dk r
    #   −Dg u + y                   = Cg xg + d + Dg d_u
    M = np.block([[np.eye(nu) - Dq @ Dm, Dk + Dq], [-Dg, np.eye(ny)]])
    _check_well_posed(Dq, Dm, Dk, Dg)
    Sx = np.zeros((nu + ny, n))
    Sx[:nu, ik] = Ck
    Sx[:nu, iq] = -Cq
    Sx[:nu, im] = Dq @ Cm
    Sx[nu:, ig] = Cg
    nw = 2 * ny + nu
    Sw = np.zeros((nu + ny, nw))
    Sw[:nu, :ny] = Dk
    Sw[nu:, ny:2 * ny] = np.eye(ny)
    Sw[nu:, 2 * ny:] = Dg
    Mi = np.linalg.inv(M)
    Ux, Uw = (Mi @ Sx)[:nu], (Mi @ Sw)[:nu]
    Yx, Yw = (Mi @ Sx)[nu:], (Mi @ Sw)[nu:]
    # raw residual r = y − Cm xm − Dm u
    Fx = Yx - Dm @ Ux
    Fx[:, im] -= Cm
    Fw = Yw - Dm @ Uw
    # reference selector for e = r − y
    Rw = np.hstack([np.eye(ny), np.zeros((ny, ny + nu))])
    Du = np.hstack([np.zeros((nu, 2 * ny)), np.eye(nu)])  # selects d_u
    A = np.zeros((n, n))
    B = np.zeros((n, nw))
    A[ig] = Bg @ Ux
    A[ig, ig] += Ag
    B[ig] = Bg @ (Uw + Du)
    A[ik] = -Bk @ Yx
    A[ik, ik] += Ak
    B[ik] = Bk @ (Rw - Yw)
    if k0 is not None:  # −L_K v' with v' = u − Ck xk − Dk e (K0's own residual)
        A[ik] -= k0.L @ (Ux + Dk @ Yx)
        A[ik, ik] += k0.L @ Ck
        B[ik] -= k0.L @ (Uw - Dk @ (Rw - Yw))
    L = factors.L  # the internal model observes G_N through r (0 if G_N stable)
    A[im] = Bm @ Ux - L @ Fx
    A[im, im] += Am
    B[im] = Bm @ Uw - L @ Fw
    A[iq] = Bq @ Fx
    A[iq, iq] += Aq
    B[iq] = Bq @ Fw
    C = np.vstack([Yx, Ux, factors.H @ Fx])
    D = np.vstack([Yw, Uw, factors.H @ Fw])
    return statespace(A, B, C, D, Ns.dt)


def gimc_controller(G_N, K0, Q=None, *, k0_coprime: bool = False) -> ct.StateSpace:
    """The GIMC controller as one system: inputs ``[r (ny); y (ny)]``, output ``u (nu)``.

    Its blocks (:func:`gimc_blocks`: K0's side, the internal model or the observer of an
    unstable G_N, and Q) connected by :func:`connect_gimc`, the path the sampled
    controller of :func:`lmi_gimc.export.discrete_implementation` takes too.
    """
    return connect_gimc(*gimc_blocks(G_N, K0, Q, k0_coprime=k0_coprime))


def gimc_blocks(G_N, K0, Q, *, k0_coprime: bool = False):
    """The GIMC controller's three blocks ``(R, K, Q)``, as an implementation runs them.

    ``R``: the residual generator, inputs ``[u; y]``, output ``f`` (``y − G_N u``; for an
    unstable G_N the observer ``x̂' = A x̂ + B u − L r``, ``f = H r``,
    ``r = y − C x̂ − D u``). ``K``: the K0 side, inputs ``[e; v]``, output ``u``
    (``u = K0 e + v``; with ``k0_coprime`` the injection of
    :func:`lmi_gimc.coprime.k0_injection`). ``Q``: ``f → Q f``, and ``v = −Q f``.
    :func:`connect_gimc` closes them.
    """
    Ns, Ks = as_statespace(G_N, name="G_N"), as_statespace(K0, name="K0")
    fac = left_coprime(Ns)
    R = _residual_generator(*ss_matrices(Ns), fac.L, fac.H, Ns.dt)
    Ak, Bk, Ck, Dk = ss_matrices(Ks)
    nu = Ck.shape[0]
    Uv, Xv = k0_injection(Ks) if k0_coprime else (np.eye(nu), np.zeros((Ak.shape[0], nu)))
    K = statespace(Ak, np.hstack([Bk, Xv]), Ck, np.hstack([Dk, Uv]), Ks.dt)
    ny = Ns.noutputs
    Qs = (statespace(np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((nu, 0)),
                     np.zeros((nu, ny)), Ns.dt) if Q is None else as_statespace(Q, name="Q"))
    return R, K, Qs


def _residual_generator(A, B, C, D, L, H, dt) -> ct.StateSpace:
    """``x̂⁺ = A x̂ + B u − L r``, ``r = y − C x̂ − D u``, ``f = H r``: inputs ``[u; y]``."""
    return statespace(A + L @ C, np.hstack([B + L @ D, -L]), -H @ C,
                      np.hstack([-H @ D, H]), dt)


def sampled_residual_generator(G_N, dt: float) -> ct.StateSpace:
    """The residual generator of :func:`gimc_blocks` for the ZOH-sampled G_N.

    The model and the observer's injection are sampled together, ``(A, [B, L])`` by a
    zero-order hold (``A_d = e^{A T}``, ``[B_d, L_d] = ∫₀ᵀ e^{A s} ds [B, L]``): the
    estimation error then obeys ``e⁺ = (A_d + L_d C) e`` at the samples, so the residual
    of the nominal ZOH-sampled plant is zero exactly (for a stable G_N, ``L = 0`` and this
    is ZOH(G_N) itself). Raises LinearSystemError if ``A_d + L_d C`` is not stable (``T``
    too long for the continuous observer gain).
    """
    Ns = as_statespace(G_N, name="G_N")
    if not is_continuous(Ns):
        raise SystemError_("sampled_residual_generator: G_N must be continuous (it is "
                           "sampled here)")
    if isinstance(dt, bool) or not (isinstance(dt, int | float) and math.isfinite(dt)
                                    and dt > 0):
        raise SystemError_(f"sampled_residual_generator: dt must be a sample time > 0 in "
                           f"seconds, got {dt!r}")
    fac = left_coprime(Ns)
    A, B, C, D = ss_matrices(Ns)
    n, nu = A.shape[0], B.shape[1]
    M = np.zeros((n + nu + fac.L.shape[1], n + nu + fac.L.shape[1]))
    M[:n, :n], M[:n, n:] = A, np.hstack([B, fac.L])
    E = sla.expm(M * float(dt))
    Ad, Bd, Ld = E[:n, :n], E[:n, n:n + nu], E[:n, n + nu:]
    R = _residual_generator(Ad, Bd, C, D, Ld, fac.H, float(dt))
    if n and np.max(np.abs(np.linalg.eigvals(Ad + Ld @ C))) >= 1:
        raise SystemError_(f"the sampled observer of G_N is unstable at T = {dt:g} s")
    return R


def connect_gimc(R, K, Q) -> ct.StateSpace:
    """The controller of the blocks of :func:`gimc_blocks` (any time base, the same for
    the three): inputs ``[r; y]``, output ``u``, states ``[x_K; x_R; x_Q]``.

    Solves ``u = K [r − y; v]``, ``f = R [u; y]``, ``v = −Q f`` for ``u``; raises
    LinearSystemError when that algebraic loop is singular."""
    (AK, BK, CK, DK), (AR, BR, CR, DR), (AQ, BQ, CQ, DQ) = (ss_matrices(X) for X in (K, R, Q))
    ny, nu = CR.shape[0], CK.shape[0]
    if BR.shape[1] != nu + ny or BK.shape[1] != ny + nu or (CQ.shape[0], BQ.shape[1]) != (
            nu, ny):
        raise SystemError_(f"connect_gimc: R must map [u; y] ({nu} + {ny}) to f ({ny}), K "
                           f"[e; v] ({ny} + {nu}) to u ({nu}), Q f to v ({nu}x{ny}); got R "
                           f"{CR.shape[0]}x{BR.shape[1]}, K {nu}x{BK.shape[1]}, Q "
                           f"{CQ.shape[0]}x{BQ.shape[1]}")
    if len({sample_time(X) for X in (R, K, Q)}) > 1:
        raise SystemError_("connect_gimc: R, K and Q must share one time base")
    BKe, BKv, DKe, DKv = BK[:, :ny], BK[:, ny:], DK[:, :ny], DK[:, ny:]
    BRu, BRy, DRu, DRy = BR[:, :nu], BR[:, nu:], DR[:, :nu], DR[:, nu:]
    nk, nr, nq = AK.shape[0], AR.shape[0], AQ.shape[0]
    E = np.eye(nu) + DKv @ DQ @ DRu
    if np.linalg.cond(E) > 1e12:
        raise SystemError_("ill-posed GIMC controller (algebraic loop through Q)")
    X = np.hstack([CK, -DKv @ DQ @ CR, -DKv @ CQ])
    Ux = np.linalg.solve(E, X)
    Ur = np.linalg.solve(E, DKe)
    Uy = np.linalg.solve(E, -(DKe + DKv @ DQ @ DRy))
    Fx = np.hstack([np.zeros((ny, nk)), CR, np.zeros((ny, nq))]) + DRu @ Ux
    Fr, Fy = DRu @ Ur, DRy + DRu @ Uy
    Vx = np.hstack([np.zeros((nu, nk + nr)), -CQ]) - DQ @ Fx
    Vr, Vy = -DQ @ Fr, -DQ @ Fy
    A = np.zeros((nk + nr + nq, nk + nr + nq))
    A[:nk, :nk], A[nk:nk + nr, nk:nk + nr], A[nk + nr:, nk + nr:] = AK, AR, AQ
    A += np.vstack([BKv @ Vx, BRu @ Ux, BQ @ Fx])
    Br = np.vstack([BKe + BKv @ Vr, BRu @ Ur, BQ @ Fr])
    By = np.vstack([-BKe + BKv @ Vy, BRu @ Uy + BRy, BQ @ Fy])
    return statespace(A, np.hstack([Br, By]), Ux, np.hstack([Ur, Uy]),
                      as_statespace(R).dt)


def feedback_loop(G, C) -> ct.StateSpace:
    """Plant ``G`` (u → y) under the two-input controller ``C`` (``u = C [r; y]``): inputs
    ``r``, outputs ``[y; u]``, states ``[x_G; x_C]``. It is :func:`lmi_gimc.lft` of the
    plant with ``w = r``, ``z = [y; u]`` and the measurement ``[r; y]``; LinearSystemError
    for an ill-posed loop."""
    Ag, Bg, Cg, Dg = ss_matrices(as_statespace(G, name="G"))
    ny, nu, ng = Cg.shape[0], Bg.shape[1], Ag.shape[0]
    Z = np.zeros
    P = statespace(Ag, np.hstack([Z((ng, ny)), Bg]),
                   np.vstack([Cg, Z((nu, ng)), Z((ny, ng)), Cg]),
                   np.block([[Z((ny, ny)), Dg], [Z((nu, ny)), np.eye(nu)],
                             [np.eye(ny), Z((ny, nu))], [Z((ny, ny)), Dg]]),
                   as_statespace(G).dt)
    return lft(P, C, 2 * ny, nu)


def _check_well_posed(Dq, Dm, Dk, Dg) -> None:
    """Refuse a singular algebraic loop. Its matrix is invertible iff its Schur complement
    is; judged against the size of its terms (a large feedthrough of Q alone does not make
    the loop ill-posed)."""
    terms = (np.eye(Dq.shape[0]), Dq @ Dm, (Dk + Dq) @ Dg)
    schur = terms[0] - terms[1] + terms[2]
    size = sum(float(np.linalg.norm(t, 2)) for t in terms)
    if np.linalg.svd(schur, compute_uv=False).min(initial=np.inf) <= 1e-12 * size:
        raise SystemError_("ill-posed GIMC loop (algebraic loop through the feedthroughs)")


def _q_on_raw_residual(Q, ny: int, nu: int, H: np.ndarray, k0=None):
    """The matrices of ``Q`` fed by the raw residual ``r`` (``f = H r``, see
    :mod:`lmi_gimc.coprime`), its output ``v`` entering as ``H_K^{-1} v`` when K0 is
    implemented from its factors ``k0`` (:func:`lmi_gimc.coprime.k0_injection`); a zero Q
    for ``None``."""
    if Q is None:
        return np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((nu, 0)), np.zeros((nu, ny))
    Qs = as_statespace(Q, name="Q")
    if Qs.ninputs != ny or Qs.noutputs != nu:
        raise SystemError_(f"Q is {Qs.noutputs}x{Qs.ninputs}; expected {nu}x{ny}")
    Aq, Bq, Cq, Dq = ss_matrices(Qs)
    if k0 is not None:
        Cq, Dq = np.linalg.solve(k0.H, Cq), np.linalg.solve(k0.H, Dq)
    return Aq, Bq @ H, Cq, Dq @ H


@dataclass(frozen=True)
class GimcLoop:
    """A GIMC controller ``(G_N, K0, Q)`` and the closed-loop maps it gives.

    ``Q=None`` represents the plain loop with K0 alone (the PI reference of the paper).
    """

    G_N: ct.StateSpace
    K0: ct.StateSpace
    Q: ct.StateSpace | None = None
    #: K0 implemented from its coprime factors (:func:`gimc_closed_loop`)
    k0_coprime: bool = False

    def closed_loop(self, G=None) -> ct.StateSpace:
        """Inputs ``[r; d; d_u]``, outputs ``[y; u; f]`` at plant ``G`` (default nominal)."""
        return gimc_closed_loop(self.G_N if G is None else G, self.G_N, self.K0, self.Q,
                                k0_coprime=self.k0_coprime)

    def maps(self, G=None) -> dict[str, ct.StateSpace]:
        """Closed-loop maps ``yr, yd, ur, ud`` (output disturbance) and ``ydu, udu``
        (input disturbance)."""
        CL = self.closed_loop(G)
        ny, nu = self.G_N.noutputs, self.G_N.ninputs
        y, u = slice(0, ny), slice(ny, ny + nu)
        r, d, du = slice(0, ny), slice(ny, 2 * ny), slice(2 * ny, 2 * ny + nu)
        def sub(o, i):
            return statespace(CL.A, np.asarray(CL.B)[:, i], np.asarray(CL.C)[o],
                              np.asarray(CL.D)[o, i], CL.dt)
        return {"yr": sub(y, r), "yd": sub(y, d), "ur": sub(u, r), "ud": sub(u, d),
                "ydu": sub(y, du), "udu": sub(u, du)}

    def is_stable(self, G=None) -> bool:
        """Internal stability of the implementation on plant G (default nominal)."""
        return is_stable(self.closed_loop(G))

    def controller(self) -> ct.StateSpace:
        """The whole controller, ``u = C [r; y]`` (:func:`gimc_controller`)."""
        return gimc_controller(self.G_N, self.K0, self.Q, k0_coprime=self.k0_coprime)

    def complementary_sensitivity(self) -> ct.StateSpace:
        """Nominal ``T = S0 G_N (K0 + Q M̃)`` (``Ṽ^{-1} Q M̃`` with ``k0_coprime``): the map
        seen by a multiplicative uncertainty.

        Realised as the map from an input-multiplicative perturbation signal
        (``y += G_N w``) to ``−u``; equal to the output form for SISO loops.
        """
        # An input-multiplicative perturbation enters as an input disturbance d_u = Δ u;
        # the map it sees is d_u -> −u.
        return -self.maps()["udu"]


def disturbance_rejection_db(loop: GimcLoop, omega) -> np.ndarray:
    """|T_yd(jω)| in dB at the nominal plant (largest singular value for MIMO)."""
    H = frequency_response(loop.maps()["yd"], omega)
    s = largest_singular_values(H)
    with np.errstate(divide="ignore"):
        return 20 * np.log10(s)


@dataclass(frozen=True)
class RobustStability:
    """Small-gain robust-stability test for ``G = G_N (1 + Δ)``.

    ``peak = ‖W_Δ T‖∞`` with the uncertainty weight (or the constant bound) ``W_Δ``;
    the loop is robustly stable for every stable Δ with ‖Δ/W_Δ‖∞ < 1 when ``peak ≤ 1``.
    ``margin = 1/peak`` is the factor by which the uncertainty could grow. ``holds``
    allows ``peak`` to exceed 1 by 1e-9 relative: rounding in the norm of a loop whose
    exact peak is 1 (e.g. ``T(0) = 1`` under integral action, where ``‖Δ‖∞ < 1`` strictly
    still gives ``‖ΔT‖∞ < 1``).
    """

    peak: float
    peak_frequency: float
    margin: float
    holds: bool

    def to_dict(self) -> dict:
        """Plain data (:func:`json_number`)."""
        return {"peak": json_number(self.peak), "margin": json_number(self.margin),
                "holds": self.holds, "peak_frequency": json_number(self.peak_frequency)}


def robust_stability(loop: GimcLoop, weight=None, bound: float = 1.0) -> RobustStability:
    """Robust stability against multiplicative uncertainty (small-gain theorem).

    The uncertainty is ``W_Δ = bound · weight`` (``weight`` a transfer function, ``1``
    when omitted; ``bound`` on ``‖Δ‖∞``), as in :mod:`lmi_gimc.gimc_robust`. The
    condition is ``‖W_Δ T‖∞ ≤ 1`` with ``T = S0 G_N (K0 + Q M̃)`` — sufficient, and
    necessary for unstructured Δ. (The paper's eq. (9) writes ``K0 − Q``: a sign typo, see
    :mod:`lmi_gimc.formulation`.)
    """
    T = loop.complementary_sensitivity()
    WT = (T * as_statespace(weight) if weight is not None else T) * float(bound)
    peak, w = hinf_norm(WT, return_frequency=True)
    margin = 0.0 if np.isinf(peak) else (np.inf if peak == 0 else 1.0 / peak)
    return RobustStability(float(peak), float(w), float(margin), bool(peak <= 1.0 + 1e-9))


#: A sampled implementation represents a controller pole faithfully when the Nyquist
#: frequency π/T is at least this many times the pole's magnitude.
NYQUIST_FACTOR = 10.0
# Thresholds of the warnings of :func:`implementability` (dimensionless ratios).
_PEAK_CONTROL_RATIO = 10.0
_HF_GAIN_RATIO = 100.0
_POLE_RATIO = 100.0


@dataclass(frozen=True)
class Implementability:
    """What implementing a controller asks of the actuator, the sensor and the sampler.

    Attributes
    ----------
    name : str
        The implemented system (``"Q"`` for GIMC, ``"K"`` for a plain design).
    peak_control : float
        ``max |u(t)|`` over the scenario's nominal response, every control channel
        (plant input units).
    peak_control_reference : float or None
        The same for the reference loop (K0 alone) when there is one.
    hf_gain : float
        ``σ̄(C(j∞))`` (the feedthrough; ``σ̄(C(−1))`` in discrete time): the gain with which
        high-frequency measurement noise reaches the control.
    hf_gain_reference : float or None
        The same for the reference controller K0, when there is one.
    peak_gain, peak_gain_frequency : float
        Exact ``‖C‖∞`` (:func:`lmi_gimc.hinf_norm`; ``inf`` if C is unstable) and where
        (rad/s).
    fastest_pole : float
        Largest pole magnitude of C, rad/s (0 for a static C).
    plant_fastest_pole : float
        Largest pole magnitude of the generalized design plant, rad/s.
    sample_time : float
        Longest sample time for the fastest pole, ``π / (NYQUIST_FACTOR · fastest_pole)``
        seconds (``inf`` for a static C; the own ``dt`` of a discrete C).
    warnings : tuple of str
        One sentence per extreme figure: peak control more than 10× the reference loop's,
        high-frequency gain more than 100× the reference controller's, fastest pole more
        than 100× the design plant's.
    """

    name: str
    peak_control: float
    peak_control_reference: float | None
    hf_gain: float
    hf_gain_reference: float | None
    peak_gain: float
    peak_gain_frequency: float
    fastest_pole: float
    plant_fastest_pole: float
    sample_time: float
    warnings: tuple[str, ...]

    def to_dict(self) -> dict:
        """Plain data (:func:`json_number`)."""
        return {k: (list(v) if k == "warnings" else json_number(v))
                for k, v in self.__dict__.items()}


def _hf_gain(sys) -> float:
    if is_continuous(sys):
        D = np.asarray(sys.D, dtype=float)
        return float(np.linalg.norm(D, 2)) if D.size else 0.0
    H = frequency_response(sys, [math.pi / sample_time(sys)])[0]
    return float(np.linalg.norm(H, 2))


def _warnings(f: Implementability) -> tuple[str, ...]:
    out = []
    ref = f.peak_control_reference
    if ref and f.peak_control > _PEAK_CONTROL_RATIO * ref:
        out.append(f"peak control {f.peak_control:.3g} is {f.peak_control / ref:.3g}× that "
                   f"of K0 alone ({ref:.3g}) in the scenario")
    ref = f.hf_gain_reference
    if ref and f.hf_gain > _HF_GAIN_RATIO * ref:
        out.append(f"|{f.name}(j∞)| = {f.hf_gain:.3g} is {f.hf_gain / ref:.3g}× the "
                   f"high-frequency gain of K0 ({ref:.3g}): measurement noise reaches u "
                   "that much more amplified")
    if f.plant_fastest_pole > 0 and f.fastest_pole > _POLE_RATIO * f.plant_fastest_pole:
        out.append(f"fastest pole of {f.name} at {f.fastest_pole:.3g} rad/s is "
                   f"{f.fastest_pole / f.plant_fastest_pole:.3g}× the fastest pole of the "
                   f"design plant ({f.plant_fastest_pole:.3g} rad/s): a sampled "
                   f"implementation needs a sample time of {f.sample_time:.2g} s or less")
    return tuple(out)


def implementability(controller, design_plant, *, peak_control: float,
                     reference=None, peak_control_reference: float | None = None,
                     name: str = "Q") -> Implementability:
    """The implementability figures of ``controller``, with a warning for each extreme one.

    Parameters
    ----------
    controller : control.StateSpace
        The system to implement (Q of GIMC, or K of a plain design).
    design_plant : control.StateSpace
        The generalized plant it was designed on (its fastest pole is the reference for
        the controller's).
    peak_control : float
        ``max |u(t)|`` of the scenario with this controller.
    reference : control.StateSpace, optional
        The reference controller (K0 of GIMC) for the high-frequency gain.
    peak_control_reference : float, optional
        ``max |u(t)|`` of the scenario with the reference loop.
    name : str
        How the warnings name the controller.
    """
    C = as_statespace(controller, name=name)
    fastest = fastest_pole(C)
    if not is_continuous(C):
        period = sample_time(C)
    else:
        period = math.pi / (NYQUIST_FACTOR * fastest) if fastest > 0 else math.inf
    peak, w = hinf_norm(C, return_frequency=True)
    f = Implementability(
        name=name, peak_control=float(peak_control),
        peak_control_reference=None if peak_control_reference is None
        else float(peak_control_reference),
        hf_gain=_hf_gain(C),
        hf_gain_reference=None if reference is None else _hf_gain(as_statespace(reference)),
        peak_gain=float(peak), peak_gain_frequency=float(w), fastest_pole=fastest,
        plant_fastest_pole=fastest_pole(as_statespace(design_plant)), sample_time=period,
        warnings=())
    return dataclasses.replace(f, warnings=_warnings(f))
