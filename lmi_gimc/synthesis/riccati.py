"""Glover–Doyle (DGKF) γ-iteration on two Riccati equations: the library's own reference.

Pure numpy/scipy, bounded in time (every loop has a cap), and explicit about when the
theory does not apply: a singular problem raises :class:`AssumptionError` naming the
failed assumption and the fix, instead of hanging or returning garbage.

Method
------
Let ``P`` be partitioned as (w, u) -> (z, y) (see :mod:`lmi_gimc.systems`; controller
``u = K y`` with positive feedback, closed loop ``lft(P, K)``), with ``m1 = dim w``,
``m2 = dim u``, ``p1 = dim z``, ``p2 = dim y``. The synthesis goes through these steps,
each undone on the controller in reverse order:

1. *Discrete time* (``P.dt != 0``): the plant is mapped to continuous time by the
   bilinear (Cayley) transform ``z = (1 + s)/(1 - s)``, which maps the unit circle onto
   the imaginary axis (``e^{jθ} ↔ jω``, ``ω = tan(θ/2)``) and the open unit disc onto the
   open left half-plane, so it preserves both internal stability and the H∞ norm of every
   closed loop. The continuous controller is mapped back by the inverse transform (see
   :func:`bilinear_to_continuous`, :func:`bilinear_to_discrete`). The assumptions are those
   of the continuous equivalent: its ``D12`` is ``P12(z = -1)``.
2. *Assumptions* A1–A5 of :mod:`lmi_gimc.assumptions` are checked; any failure raises
   :class:`AssumptionError` (unless ``regularize`` is given, see below).
3. *Scaling*: a diagonal state similarity balancing ``[[A, B], [C, 0]]`` (transfer
   behaviour unchanged; u and y are scaled by the normalisation of step 4).
4. *Normalisation* of ``D12`` and ``D21`` by SVDs: ``z̃ = Uzᵀ z``, ``w = Uw w̃`` with
   orthogonal ``Uz``, ``Uw`` (the norm of every closed loop is unchanged), ``ũ = R12 u``,
   ``ỹ = R21⁻¹ y`` with invertible ``R12``, ``R21`` (a controller ``K̃`` of the normalised
   plant gives ``K = R12⁻¹ K̃ R21⁻¹``). Afterwards ``D12 = [0; I]`` and ``D21 = [0, I]``.
5. *Loop shift* for ``D22 ≠ 0`` [SLC89]: the design uses the plant with ``D22 = 0``; its
   controller ``K0`` becomes ``K = K0 (I + D22 K0)⁻¹`` for the true plant (the two closed
   loops are identical). ``D11 ≠ 0`` needs no shift: the general formulas below carry it.
6. *γ test* — Theorem 17.1 of [ZDG96] (the "general case", from [GD88]). With
   ``D1• = [D11, D12]``, ``D•1 = [D11; D21]``, ``R = D1•ᵀD1• − diag(γ²I_m1, 0)``,
   ``R̃ = D•1D•1ᵀ − diag(γ²I_p1, 0)``::

       H∞ = [[A, 0], [−C1ᵀC1, −Aᵀ]] − [[B], [−C1ᵀD1•]] R⁻¹ [D1•ᵀC1, Bᵀ]
       J∞ = [[Aᵀ, 0], [−B1B1ᵀ, −A]] − [[Cᵀ], [−B1D•1ᵀ]] R̃⁻¹ [D•1B1ᵀ, C]

   a stabilising controller with ``‖lft(P, K)‖∞ < γ`` exists iff
   (i) ``γ > max(σ̄[D1111, D1112], σ̄[D1111ᵀ, D1121ᵀ])``,
   (ii) ``X∞ = Ric(H∞)`` exists and ``X∞ ⪰ 0``, (iii) ``Y∞ = Ric(J∞)`` exists and
   ``Y∞ ⪰ 0``, (iv) ``ρ(X∞Y∞) < γ²``. ``Ric`` is computed from the stable invariant
   subspace of the Hamiltonian by an ordered real Schur form, ``X = X2 X1⁻¹``, with the
   numerical decisions below.
7. *γ bracket and bisection*: the lower end is the largest of the ``D11`` (Parrott)
   bound (i), a frequency-wise Parrott bound (valid for singular problems too) and the
   Nehari (Hankel-norm) bound ``dist(U~ T11 V~, RH∞)`` of the Youla parametrisation
   around the H2 gains (U inner, V co-inner; exact for one-block problems, ``nan`` —
   not used — when it cannot be computed reliably), see :func:`gamma_lower_bound`. The
   upper end is the exact closed-loop norm of a stabilising (H2/LQG) controller, doubled
   (at most ``_MAX_DOUBLINGS`` times) until the test passes. Bisection (geometric mean) then runs
   until ``hi − lo ≤ gtol·hi``, at most ``max_iter`` steps (:class:`SolverError` beyond).
   ``gamma_opt`` is the smallest γ that passed, ``gamma_opt_accuracy = hi − lo``.
8. *Controller*: the central controller of [ZDG96, Thm 17.1] at
   ``γ_target = (1 + backoff)·γ_opt`` (the central controller at γ_opt itself is often
   near-improper). With ``F = −R⁻¹[D1•ᵀC1 + BᵀX∞] = [F11; F12; F2]``,
   ``L = −[B1D•1ᵀ + Y∞Cᵀ]R̃⁻¹ = [L11, L12, L2]``, ``Z = (I − γ⁻²Y∞X∞)⁻¹``,
   ``D̂11 = −D1121D1111ᵀ(γ²I − D1111D1111ᵀ)⁻¹D1112 − D1122``::

       AK = A + BF − B̂1 (C2 + F12),   B̂1 = −Z L2 + Z (B2 + L12) D̂11,
       CK = F2 − D̂11 (C2 + F12),       DK = D̂11,   K = [[AK, B̂1], [CK, DK]].

   (The factors ``D̂12``, ``D̂21`` of the full parametrisation cancel in the central one.)

Numerical decisions (stated tolerances)
---------------------------------------
* A Hamiltonian eigenvalue is on the imaginary axis when
  ``|Re λ| ≤ AXIS_TOL·(1 + |λ|)`` (``AXIS_TOL = 1e-8``): then ``H ∉ dom(Ric)`` at this γ.
  Near the γ where eigenvalues reach the axis they move like ``sqrt(γ − γc)``, so at a
  relative distance 1e-9 from it they are still ~3e-5·|λ| away — far above the threshold.
* ``X1`` with condition number above ``X1_COND_MAX = 1e12`` counts as singular
  (``H ∉ dom(Ric)``, the Riccati solution is at or near infinity): infeasible, no crash.
* ``X ⪰ 0`` when ``λ_min(X) ≥ −(PSD_TOL·‖X‖₂ + eps·cond(X1)·(100·‖X‖₂ + 1000))``
  (``PSD_TOL = 1e-8``): relative, because X may be legitimately singular (or zero, e.g.
  Y∞ = 0 when the measurement is the disturbance itself), plus the rounding of
  ``X2 X1⁻¹`` computed from an orthonormal basis ``[X1; X2]``, which grows with
  ``cond(X1)``. Loss of ``X ⪰ 0`` as γ decreases happens through X escaping to
  infinity, where the negative eigenvalue is of the order of ``‖X‖``, far beyond this.
* ``ρ(X∞Y∞) < γ²`` is tested strictly, in floating point.
* ``R`` (or ``R̃``) with reciprocal condition number below 1e-14 counts as singular. As a
  consequence an optimum γ_opt ≈ 0 (a plant whose w can be cancelled exactly) is only
  resolved down to about 1e-7·‖D‖: the reported γ_opt is then tiny but not relatively
  accurate (the delivered controller is still verified).
* Frequencies where ``jωI − A`` has condition number above 1e12 (a pole on the axis) are
  skipped by the frequency-wise lower bound.
* The Hankel (Nehari) lower bound is ``nan`` (not used) unless the H2 Riccati residuals,
  relative to the size of their terms, are at most ``INNER_TOL = 1e-9`` (the Youla
  factors are then inner / co-inner to that accuracy; observed ≤ 1e-12 on the problem
  files and ~1e-16 on random plants), ``A + B2F2`` and ``A + L2C2`` are stable, and no
  eigenvalue of the realisation of ``U~ T11 V~`` is within ``1e-9·(1 + |λ|)`` of the axis.

Regularisation
--------------
For a singular problem (``D12`` or ``D21`` rank deficient, or a P12/P21 zero on the axis)
``regularize=eps`` designs for the openly perturbed plant of :func:`regularize_plant`
(``ε·u`` appended to z, ``ε·w_extra`` added to y). Every closed loop of the perturbed
plant contains the original one as a sub-block, so ``γ_opt(P_ε)`` is an *upper bound* on
the infimum of the original problem, non-increasing as ε decreases;
:func:`regularized_gamma_sequence` tabulates it. The controller designed for ``P_ε`` is
verified on the ORIGINAL plant: ``design.gamma`` is its exact norm there (≤ the target),
``design.gamma_opt`` is ``γ_opt(P_ε)``; ``info["regularized"] = eps`` and
``info["note"]`` say so.

References
----------
[ZDG96] K. Zhou, J. C. Doyle and K. Glover, *Robust and Optimal Control*, Prentice Hall,
1996, Chapter 17 ("H∞ Control: General Case"), Theorem 17.1.
[GD88] K. Glover and J. C. Doyle, "State-space formulae for all stabilizing controllers
that satisfy an H∞-norm bound and relations to risk sensitivity", Systems & Control
Letters 11 (1988) 167–172.
[Neh57] Z. Nehari, "On bounded bilinear forms", Annals of Mathematics 65 (1957) 153–162.
[Fra87] B. A. Francis, *A Course in H∞ Control Theory*, Lecture Notes in Control and
Information Sciences 88, Springer, 1987.
[Glo84] K. Glover, "All optimal Hankel-norm approximations of linear multivariable systems
and their L∞-error bounds", Int. J. Control 39 (1984) 1115–1193.
[SLC89] M. G. Safonov, D. J. N. Limebeer and R. Y. Chiang, "Simplifying the H∞ theory via
loop-shifting, matrix-pencil and descriptor concepts", Int. J. Control 50 (1989)
2467–2488.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla

from ..assumptions import Assumption, failed_assumptions
from ..errors import (
    AssumptionError,
    InfeasibleError,
    LmiGimcError,
    SolverError,
    SystemError_,
)
from ..norms import hinf_norm
from ..systems import (
    PlantBlocks,
    as_statespace,
    balance_states,
    is_continuous,
    lft,
    partition,
    ss_matrices,
    statespace,
)
from .result import Design

__all__ = [
    "hinfsyn_riccati",
    "riccati_feasible",
    "gamma_lower_bound",
    "regularize_plant",
    "regularized_gamma_sequence",
    "RegularizedGamma",
    "bilinear_to_continuous",
    "bilinear_to_discrete",
    "AXIS_TOL",
    "X1_COND_MAX",
    "PSD_TOL",
    "INNER_TOL",
]

#: relative distance from the imaginary axis below which a Hamiltonian eigenvalue is on it
AXIS_TOL = 1e-8
#: condition number of X1 above which ``X = X2 X1⁻¹`` is taken as non-existent
X1_COND_MAX = 1e12
#: relative tolerance of the ``X ⪰ 0`` decision (scaled up with cond(X1), see module doc)
PSD_TOL = 1e-8
#: relative H2 Riccati residual above which the Hankel bound is not used (U, V not inner)
INNER_TOL = 1e-9
#: cap on the doublings of the upper end of the γ bracket
_MAX_DOUBLINGS = 60
_EPS = float(np.finfo(float).eps)


# ---------------------------------------------------------------------------------------
# Bilinear transform
# ---------------------------------------------------------------------------------------

def bilinear_to_continuous(sys) -> ct.StateSpace:
    """Continuous equivalent of a discrete system by ``z = (1 + s)/(1 - s)``.

    ``Gc(s) = Gd((1 + s)/(1 - s))``: ``Gc(jω) = Gd(e^{jθ})`` with ``ω = tan(θ/2)`` (θ in
    rad/sample), so the H∞ norm is preserved and the open unit disc maps onto the open left
    half-plane (stability preserved). Realisation (``E = I + A``)::

        Ac = E⁻¹(A − I),  Bc = √2 E⁻¹B,  Cc = √2 C E⁻¹,  Dc = D − C E⁻¹ B.

    The sampling time is not used (the map is a change of frequency variable).

    Raises
    ------
    SystemError_
        If the system is continuous, or has a pole at ``z = −1`` (which would map to
        ``s = ∞``).
    """
    sys = as_statespace(sys, name="sys")
    if is_continuous(sys):
        raise SystemError_("bilinear_to_continuous expects a discrete-time system")
    A, B, C, D = ss_matrices(sys)
    n = A.shape[0]
    if n == 0:
        return statespace(A, B, C, D, 0)
    E = np.eye(n) + A
    if not np.all(np.isfinite(E)) or np.linalg.cond(E) > 1e12:
        raise SystemError_(
            "the discrete system has a pole at (or numerically at) z = -1, which the "
            "bilinear transform z = (1+s)/(1-s) maps to s = infinity; the Riccati method "
            "cannot be applied through this transform (use method='lmi')"
        )
    EiA = np.linalg.solve(E, A - np.eye(n))
    EiB = np.linalg.solve(E, B)
    CEi = np.linalg.solve(E.T, C.T).T
    return statespace(EiA, math.sqrt(2.0) * EiB, math.sqrt(2.0) * CEi, D - C @ EiB, 0)


def bilinear_to_discrete(sys, dt) -> ct.StateSpace:
    """Inverse of :func:`bilinear_to_continuous`: ``Gd(z) = Gc((z − 1)/(z + 1))``.

    Realisation (``F = I − Ac``)::

        Ad = F⁻¹(I + Ac),  Bd = √2 F⁻¹Bc,  Cd = √2 Cc F⁻¹,  Dd = Dc + Cc F⁻¹ Bc.

    ``dt`` is the sampling time given to the result (``True`` for unspecified).

    Raises
    ------
    SystemError_
        If the system is discrete, or has a pole at ``s = 1`` (mapped to ``z = ∞``).
    """
    sys = as_statespace(sys, name="sys")
    if not is_continuous(sys):
        raise SystemError_("bilinear_to_discrete expects a continuous-time system")
    A, B, C, D = ss_matrices(sys)
    n = A.shape[0]
    if n == 0:
        return statespace(A, B, C, D, dt)
    F = np.eye(n) - A
    if not np.all(np.isfinite(F)) or np.linalg.cond(F) > 1e12:
        raise SystemError_(
            "the continuous system has a pole at (or numerically at) s = 1, which the "
            "inverse bilinear transform maps to z = infinity"
        )
    FiA = np.linalg.solve(F, np.eye(n) + A)
    FiB = np.linalg.solve(F, B)
    CFi = np.linalg.solve(F.T, C.T).T
    return statespace(FiA, math.sqrt(2.0) * FiB, math.sqrt(2.0) * CFi, D + C @ FiB, dt)


# ---------------------------------------------------------------------------------------
# Assumptions and regularisation
# ---------------------------------------------------------------------------------------
def _continuous_equivalent(P) -> ct.StateSpace:
    P = as_statespace(P, name="P")
    return P if is_continuous(P) else bilinear_to_continuous(P)


def _riccati_failures(P, nmeas: int, ncon: int) -> list[Assumption]:
    """Failed assumptions of the Riccati method, judged on the continuous equivalent."""
    return failed_assumptions(_continuous_equivalent(P), nmeas, ncon, needed_by="riccati")


_D12_NAMES = ("D12 full column rank", "P12 has no zeros on the stability boundary")
_D21_NAMES = ("D21 full row rank", "P21 has no zeros on the stability boundary")


def _assumption_message(failed: list[Assumption], discrete: bool, regularized: bool) -> str:
    names = ", ".join(a.name for a in failed)
    lines = [f"the Riccati (Glover–Doyle) method does not apply: {names}."]
    if discrete:
        lines.append(
            "(Checked on the bilinear continuous equivalent z = (1+s)/(1-s) of the discrete "
            "plant, whose D12 is P12(z = -1) and D21 is P21(z = -1).)"
        )
    for a in failed:
        lines.append(f"- {a.name}: {a.detail} — {a.meaning}.")
    only_fixable = all(a.name in _D12_NAMES + _D21_NAMES for a in failed)
    if regularized:
        lines.append("The regularisation did not cure these assumptions.")
    elif only_fixable:
        lines.append(
            "Fixes: use method='lmi' (it computes the infimum of singular problems), "
            "penalise the control / add measurement noise in the problem (e.g. a constant "
            "W2), or pass regularize=eps to design for the openly perturbed plant of "
            "regularize_plant (see regularized_gamma_sequence for the limit eps -> 0)."
        )
    return "\n".join(lines)


def regularize_plant(P, nmeas: int, ncon: int, eps: float, *, which: str = "auto"):
    """Openly perturbed plant ``P_ε`` that makes a singular problem regular.

    Exactly:

    * **D12 side** (``D12`` rank deficient or a zero of P12 on the stability boundary):
      ``ncon`` new performance outputs ``z_ε = ε·u`` are appended after the existing z
      (new rows of C1 and D11 are zero, new rows of D12 are ``ε·I``).
    * **D21 side** (``D21`` rank deficient or a zero of P21 on the boundary): ``nmeas``
      new exogenous inputs ``w_ε`` are appended after the existing w, entering only the
      measurement as ``y += ε·w_ε`` (new columns of B1 and D11 are zero, of D21 ``ε·I``).

    A zero of P12 on the axis is cured by the ``ε·u`` rows unless it is an unobservable
    (from z) mode of A on the axis, and dually for P21; what still fails is reported by
    :func:`hinfsyn_riccati`. ``ε`` is absolute, in units of z per unit of u (resp. y per
    unit of w): it depends on the scaling of u and y.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (continuous or discrete).
    nmeas, ncon : int
    eps : float
        ε > 0.
    which : {"auto", "D12", "D21", "both"}
        ``"auto"`` perturbs only the side whose assumptions fail (judged, for a discrete
        plant, on its bilinear continuous equivalent); the others force the perturbation.

    Returns
    -------
    control.StateSpace
        ``P_ε`` with inputs ``[w; w_ε; u]`` and outputs ``[z; z_ε; y]`` (same state, same
        nmeas and ncon). Its closed loop with any K contains ``lft(P, K)`` as the block
        from w to z, so ``‖lft(P, K)‖∞ ≤ ‖lft(P_ε, K)‖∞``.
    """
    eps = float(eps)
    if not (eps > 0 and math.isfinite(eps)):
        raise ValueError(f"eps must be a positive finite number, got {eps}")
    if which not in ("auto", "D12", "D21", "both"):
        raise ValueError(f"which must be 'auto', 'D12', 'D21' or 'both', got {which!r}")
    P = as_statespace(P, name="P")
    b = partition(P, nmeas, ncon)
    if which == "auto":
        names = {a.name for a in _riccati_failures(P, nmeas, ncon)}
        add_u = bool(names & set(_D12_NAMES))
        add_w = bool(names & set(_D21_NAMES))
    else:
        add_u = which in ("D12", "both")
        add_w = which in ("D21", "both")
    n, nw, nu, nz, ny = b.n, b.nw, b.nu, b.nz, b.ny
    ku = nu if add_u else 0
    kw = ny if add_w else 0
    B = np.hstack([b.B1, np.zeros((n, kw)), b.B2])
    C = np.vstack([b.C1, np.zeros((ku, n)), b.C2])
    D = np.block([
        [b.D11, np.zeros((nz, kw)), b.D12],
        [np.zeros((ku, nw)), np.zeros((ku, kw)), eps * np.eye(ku, nu)],
        [b.D21, eps * np.eye(ny, kw), b.D22],
    ])
    return statespace(b.A, B, C, D, b.dt)


# ---------------------------------------------------------------------------------------
# The normalised problem
# ---------------------------------------------------------------------------------------
@dataclass
class _Normalized:
    """Continuous, balanced, normalised plant (D12 = [0; I], D21 = [0, I]) and maps back."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D22: np.ndarray          # normalised D22, handled by the loop shift
    R12inv: np.ndarray       # u = R12inv ũ
    R21inv: np.ndarray       # ỹ = R21inv y
    cond_D12: float
    cond_D21: float
    discrete: bool
    dt: Any

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @cached_property
    def h2(self):
        """``(X2, Y2, F2, L2)`` of :func:`_h2_solutions`, solved once (the H2 controller
        of the γ bracket and the Hankel bound both use them)."""
        return _h2_solutions(self)

    @property
    def m1(self) -> int:
        return self.B1.shape[1]

    @property
    def m2(self) -> int:
        return self.B2.shape[1]

    @property
    def p1(self) -> int:
        return self.C1.shape[0]

    @property
    def p2(self) -> int:
        return self.C2.shape[0]

    @property
    def D12(self) -> np.ndarray:
        return np.vstack([np.zeros((self.p1 - self.m2, self.m2)), np.eye(self.m2)])

    @property
    def D21(self) -> np.ndarray:
        return np.hstack([np.zeros((self.p2, self.m1 - self.p2)), np.eye(self.p2)])

    def blocks(self) -> PlantBlocks:
        """The normalised plant with its (normalised) D22."""
        return PlantBlocks(self.A, self.B1, self.B2, self.C1, self.C2, self.D11, self.D12,
                           self.D21, self.D22, 0)

    def plant_without_d22(self) -> ct.StateSpace:
        B = np.hstack([self.B1, self.B2])
        C = np.vstack([self.C1, self.C2])
        D = np.block([[self.D11, self.D12], [self.D21, np.zeros((self.p2, self.m2))]])
        return statespace(self.A, B, C, D, 0)


def _prepare(P, nmeas: int, ncon: int, *, regularized: bool = False) -> _Normalized:
    """Steps 1–5 of the module docstring. Raises AssumptionError on a singular problem."""
    P = as_statespace(P, name="P")
    partition(P, nmeas, ncon)  # validates the sizes (SystemError_)
    discrete = not is_continuous(P)
    Pc = _continuous_equivalent(P)
    failed = failed_assumptions(Pc, nmeas, ncon, needed_by="riccati")
    if failed:
        raise AssumptionError(_assumption_message(failed, discrete, regularized), failed)
    b, _ = balance_states(partition(Pc, nmeas, ncon))
    m2, p2 = b.nu, b.ny
    # D12 = U diag(s) Vt, U = [U1 U2]; Uz = [U2 U1]: Uzᵀ D12 = [0; diag(s) Vt] = [0; R12]
    U, s12, Vt = np.linalg.svd(b.D12, full_matrices=True)
    Uz = np.hstack([U[:, m2:], U[:, :m2]])
    R12inv = Vt.T / s12[None, :]
    # D21 = U diag(s) [V1 V2]ᵀ; Uw = [V2 V1]: D21 Uw = [0, U diag(s)] = [0, R21]
    U2, s21, Vt2 = np.linalg.svd(b.D21, full_matrices=True)
    V = Vt2.T
    Uw = np.hstack([V[:, p2:], V[:, :p2]])
    R21inv = (U2 / s21[None, :]).T  # (U diag(s))⁻¹ = diag(1/s) Uᵀ
    nrm = _Normalized(
        A=b.A,
        B1=b.B1 @ Uw,
        B2=b.B2 @ R12inv,
        C1=Uz.T @ b.C1,
        C2=R21inv @ b.C2,
        D11=Uz.T @ b.D11 @ Uw,
        D22=R21inv @ b.D22 @ R12inv,
        R12inv=R12inv,
        R21inv=R21inv,
        cond_D12=float(s12[0] / s12[-1]),
        cond_D21=float(s21[0] / s21[-1]),
        discrete=discrete,
        dt=P.dt,
    )
    # Rounding leaves O(eps) entries where the normalised D12, D21 have exact zeros and
    # ones; the formulas use the exact [0; I], [0, I] (a perturbation of the plant at the
    # level of rounding).
    return nrm


def _parrott_d_bound(nrm: _Normalized) -> float:
    """Condition (i): max(σ̄[D1111, D1112], σ̄[D1111ᵀ, D1121ᵀ]) of the normalised plant."""
    p11 = nrm.p1 - nrm.m2
    m11 = nrm.m1 - nrm.p2
    top = nrm.D11[:p11, :]
    left = nrm.D11[:, :m11]
    a = float(np.linalg.norm(top, 2)) if top.size else 0.0
    b = float(np.linalg.norm(left, 2)) if left.size else 0.0
    return max(a, b)


def _frequency_parrott_bound(b: PlantBlocks, npoints: int = 200) -> tuple[float, float]:
    """Frequency-wise lower bound on the H∞ infimum and its frequency (rad/s).

    ``b`` are the blocks of a continuous-time plant (any realisation; regular or not).
    At every ω where P is finite and for every stabilising K, ``U⊥* Tzw(jω) = U⊥* P11(jω)``
    for ``U⊥`` orthonormal and orthogonal to the range of ``P12(jω)`` (whatever u is), and
    ``Tzw(jω) v = P11(jω) v`` for v in the kernel of ``P21(jω)``. Hence
    ``‖Tzw‖∞ ≥ max(σ̄(U⊥* P11), σ̄(P11 V⊥))`` at each ω — a sound bound (the matrix Parrott
    value; at ω = ∞ with D12, D21 of full rank it is condition (i)). ``U⊥`` is taken as
    the left singular vectors beyond the first ``m2``: if P12 has lower rank at some ω
    this subspace is still orthogonal to its range, so the bound only gets weaker, never
    unsound (likewise for ``V⊥``). ω = ∞ (the D matrix) is always included.
    """
    n, m1, m2, p1, p2 = b.n, b.nw, b.nu, b.nz, b.ny
    if p1 <= m2 and m1 <= p2:
        return 0.0, math.nan
    B = np.hstack([b.B1, b.B2])
    C = np.vstack([b.C1, b.C2])
    D = np.block([[b.D11, b.D12], [b.D21, b.D22]])

    def value(G) -> float:
        P11 = G[:p1, :m1]
        vals = [0.0]
        if p1 > m2:
            U = np.linalg.svd(G[:p1, m1:], full_matrices=True)[0]
            vals.append(float(np.linalg.norm(U[:, m2:].conj().T @ P11, 2)))
        if m1 > p2:
            Vh = np.linalg.svd(G[p1:, :m1], full_matrices=True)[2]
            vals.append(float(np.linalg.norm(P11 @ Vh[p2:].conj().T, 2)))
        return max(vals)

    best, w_best = value(D), math.inf
    if n == 0:
        return best, w_best
    lam = np.linalg.eigvals(b.A)
    mags = np.abs(lam)
    mags = mags[mags > 0]
    lo = float(np.min(mags)) if mags.size else 1.0
    hi = float(np.max(mags)) if mags.size else 1.0
    omega = np.concatenate([
        np.logspace(math.log10(lo) - 2, math.log10(hi) + 2, npoints),
        np.abs(lam.imag[lam.imag > 0]),
    ])
    for w in omega:
        M = 1j * w * np.eye(n) - b.A
        if np.linalg.cond(M) > 1e12:  # (near) pole on the axis: P not finite there
            continue
        v = value(C @ np.linalg.solve(M, B.astype(complex)) + D)
        if np.isfinite(v) and v > best:
            best, w_best = v, float(w)
    return best, w_best


def gamma_lower_bound(P, nmeas: int, ncon: int) -> dict[str, Any]:
    """Sound lower bounds on the H∞ infimum over stabilising controllers.

    The frequency-wise bound is valid for regular and singular problems alike (it needs
    no assumption beyond a finite frequency response); the other two need a regular
    problem. A discrete plant is judged on its bilinear continuous equivalent, which has
    the same closed-loop norms.

    Returns
    -------
    dict
        ``"parrott_frequency"``: the frequency-wise bound of :func:`_frequency_parrott_bound`
        on a logarithmic grid of 200 points spanning the plant's pole magnitudes ×/÷ 100,
        the imaginary parts of the poles, and ω = ∞; ``"frequency"``: where it was
        attained (rad/s of the continuous equivalent, ``inf`` for ω = ∞);
        ``"parrott_d"``: condition (i) of the γ test; ``"hankel"``: the Nehari (Hankel
        norm) bound of :func:`_hankel_bound`; ``"hankel_reason"``: why it is ``nan``
        (``""`` when available); ``"bound"``: the largest available one. ``parrott_d``
        and ``hankel`` are ``nan`` for a singular problem (the normalisation they need
        does not exist); ``hankel`` is also ``nan`` when it cannot be computed reliably.

    The Hankel bound: with the H2-optimal gains, the Youla parametrisation of all
    stabilising controllers gives closed loops ``T11 + U Q V`` (Q ∈ RH∞) with U inner
    and V co-inner, so ``‖T‖∞ ≥ dist(U~ T11 V~, RH∞)``, which by Nehari's theorem is the
    Hankel norm of the antistable part of ``U~ T11 V~`` (Nehari [Neh57]; Francis [Fra87];
    [ZDG96, Chs. 8, 12, 14]; Glover [Glo84]; references in the module docstring). It is
    exact for one-block problems (``dim z = dim u`` and ``dim w = dim y``) and captures
    the effect of right-half-plane zeros and unstable poles that the frequency-wise bound
    misses.
    """
    P = as_statespace(P, name="P")
    b = partition(_continuous_equivalent(P), nmeas, ncon)
    f, w = _frequency_parrott_bound(b)
    try:
        nrm = _prepare(P, nmeas, ncon)
    except AssumptionError:
        nrm = None
    if nrm is None:
        d, h, why = math.nan, math.nan, "singular problem (an assumption of the Riccati " \
            "method fails)"
    else:
        d = _parrott_d_bound(nrm)
        h, why = _hankel_bound(nrm)
    bound = max(v for v in (f, d, h) if not math.isnan(v))
    return {"parrott_d": d, "parrott_frequency": f, "frequency": w, "hankel": h,
            "hankel_reason": why, "bound": bound}


# ---------------------------------------------------------------------------------------
# The γ test
# ---------------------------------------------------------------------------------------
def _ric(A, B, C1, D1, gamma: float, mw: int):
    """Stabilising solution of the H∞ Riccati equation with Hamiltonian H∞ of step 6.

    ``D1 = [D11, D12]`` (rows of z), ``B = [B1, B2]``, ``mw`` = number of w columns.
    Returns ``(X, reason, diag)``; X is None when ``H ∉ dom(Ric)`` (numerically).
    """
    n = A.shape[0]
    m = B.shape[1]
    J = np.zeros((m, m))
    J[:mw, :mw] = gamma**2 * np.eye(mw)
    R = D1.T @ D1 - J
    rcond_R = 1.0 / float(np.linalg.cond(R))
    if not np.isfinite(rcond_R) or rcond_R < 1e-14:
        return None, "R is (numerically) singular", {"rcond_R": rcond_R}
    sol = np.linalg.solve(R, np.hstack([D1.T @ C1, B.T]))
    RiS, RiB = sol[:, :n], sol[:, n:]          # R⁻¹ D1ᵀ C1, R⁻¹ Bᵀ
    Ahat = A - B @ RiS
    H = np.block([
        [Ahat, -B @ RiB],
        [-C1.T @ C1 + C1.T @ D1 @ RiS, -Ahat.T],
    ])
    if n == 0:
        return np.zeros((0, 0)), "", {"min_axis_distance": math.inf}
    if not np.all(np.isfinite(H)):
        return None, "Hamiltonian has non-finite entries", {}
    try:
        T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    except (ValueError, np.linalg.LinAlgError) as err:
        return None, f"ordered Schur decomposition failed ({err})", {}
    lam = np.linalg.eigvals(T)
    dist = np.abs(lam.real) / (1.0 + np.abs(lam))
    diag: dict[str, Any] = {"min_axis_distance": float(np.min(dist))}
    if np.any(dist <= AXIS_TOL):
        return None, "Hamiltonian has eigenvalues on the imaginary axis", diag
    if sdim != n:
        return None, f"stable invariant subspace has dimension {sdim}, not {n}", diag
    X1 = Z[:n, :n]
    X2 = Z[n:, :n]
    c = float(np.linalg.cond(X1))
    diag["cond_X1"] = c
    if not np.isfinite(c) or c > X1_COND_MAX:
        return None, "X1 is (numerically) singular: the Riccati solution is at infinity", diag
    X = np.linalg.solve(X1.T, X2.T).T
    nX = float(np.linalg.norm(X, 2))
    diag["asymmetry"] = float(np.linalg.norm(X - X.T, 2) / nX) if nX > 0 else 0.0
    X = 0.5 * (X + X.T)
    ev = np.linalg.eigvalsh(X)
    diag["min_eig"] = float(ev[0])
    diag["norm"] = nX
    # relative part: the decision; absolute part: the rounding of X2 X1⁻¹ with an
    # orthonormal [X1; X2] (amplified by cond(X1)); it matters when X is legitimately
    # ~0, e.g. a trivial filter, where λ_min(X) = −2.8e-14 was seen (benchmark plant,
    # n = 12): a floor of 100·eps rejected that feasible γ and made the test
    # non-monotone in γ; 1000·eps does not (a factor ‖H‖ instead accepted infeasible γ on
    # the seed problem, whose ‖H‖ is large)
    tol = PSD_TOL * nX + 100.0 * _EPS * c * nX + 1000.0 * _EPS * c
    if ev[0] < -tol:
        return None, f"solution is not positive semidefinite (λ_min = {ev[0]:.3g})", diag
    return X, "", diag


@dataclass
class _Test:
    ok: bool
    reason: str
    gamma: float
    X: np.ndarray | None = None
    Y: np.ndarray | None = None
    rho: float = math.nan
    diag: dict[str, Any] = field(default_factory=dict)


def _test(nrm: _Normalized, gamma: float) -> _Test:
    """Conditions (i)–(iv) of step 6 at γ, on the normalised plant with D22 = 0."""
    gamma = float(gamma)
    if not (gamma > 0 and math.isfinite(gamma)):
        return _Test(False, "gamma must be positive and finite", gamma)
    dbound = _parrott_d_bound(nrm)
    if gamma <= dbound:
        return _Test(False, f"condition (i): gamma <= D11 (Parrott) bound {dbound:.6g}", gamma)
    B = np.hstack([nrm.B1, nrm.B2])
    D1dot = np.hstack([nrm.D11, nrm.D12])
    X, why, dx = _ric(nrm.A, B, nrm.C1, D1dot, gamma, nrm.m1)
    diag = {"X": dx}
    if X is None:
        return _Test(False, f"condition (ii), X-Riccati: {why}", gamma, diag=diag)
    C = np.vstack([nrm.C1, nrm.C2])
    Ddot1 = np.vstack([nrm.D11, nrm.D21])
    Y, why, dy = _ric(nrm.A.T, C.T, nrm.B1.T, Ddot1.T, gamma, nrm.p1)
    diag["Y"] = dy
    if Y is None:
        return _Test(False, f"condition (iii), Y-Riccati: {why}", gamma, X=X, diag=diag)
    rho = float(np.max(np.abs(np.linalg.eigvals(X @ Y)))) if nrm.n else 0.0
    if not rho < gamma**2:
        return _Test(False, f"condition (iv): rho(X Y) = {rho:.6g} >= gamma^2 = "
                     f"{gamma**2:.6g}", gamma, X=X, Y=Y, rho=rho, diag=diag)
    return _Test(True, "", gamma, X=X, Y=Y, rho=rho, diag=diag)


def riccati_feasible(P, nmeas: int, ncon: int, gamma: float):
    """The γ test alone: does a stabilising K with ``‖lft(P, K)‖∞ < γ`` exist?

    Conditions (i)–(iv) of [ZDG96, Thm 17.1] (module docstring, step 6) with the stated
    numerical tolerances, on the continuous, balanced and normalised equivalent of P.

    Parameters
    ----------
    P : control.StateSpace
        Regular generalized plant (continuous or discrete).
    nmeas, ncon : int
    gamma : float
        γ > 0.

    Returns
    -------
    (bool, str, dict)
        Feasibility, the reason for infeasibility (``""`` when feasible), and data:
        ``X``, ``Y`` (Riccati solutions in the state coordinates of the normalised,
        balanced continuous plant, None when not computed), ``rho`` = ρ(X∞Y∞),
        ``diagnostics`` (axis distance, cond(X1), λ_min, asymmetry for each equation).

    Raises
    ------
    AssumptionError
        If an assumption of the Riccati method fails (the test would be meaningless).
    """
    nrm = _prepare(P, nmeas, ncon)
    t = _test(nrm, gamma)
    return t.ok, t.reason, {"X": t.X, "Y": t.Y, "rho": t.rho, "diagnostics": t.diag}


# ---------------------------------------------------------------------------------------
# Controllers
# ---------------------------------------------------------------------------------------
def _central_controller(nrm: _Normalized, t: _Test):
    """Central controller of [ZDG96, Thm 17.1] for the normalised plant with D22 = 0."""
    g2 = t.gamma**2
    X, Y = t.X, t.Y
    n, m1, m2, p1, p2 = nrm.n, nrm.m1, nrm.m2, nrm.p1, nrm.p2
    p11, m11 = p1 - m2, m1 - p2
    B = np.hstack([nrm.B1, nrm.B2])
    C = np.vstack([nrm.C1, nrm.C2])
    D1dot = np.hstack([nrm.D11, nrm.D12])
    Ddot1 = np.vstack([nrm.D11, nrm.D21])
    R = D1dot.T @ D1dot
    R[:m1, :m1] -= g2 * np.eye(m1)
    Rt = Ddot1 @ Ddot1.T
    Rt[:p1, :p1] -= g2 * np.eye(p1)
    F = -np.linalg.solve(R, D1dot.T @ nrm.C1 + B.T @ X)
    L = -np.linalg.solve(Rt.T, (nrm.B1 @ Ddot1.T + Y @ C.T).T).T
    F12, F2 = F[m11:m1], F[m1:]
    L12, L2 = L[:, p11:p1], L[:, p1:]
    D1111 = nrm.D11[:p11, :m11]
    D1112 = nrm.D11[:p11, m11:]
    D1121 = nrm.D11[p11:, :m11]
    D1122 = nrm.D11[p11:, m11:]
    if p11 > 0 and m11 > 0:
        Dh11 = -D1121 @ D1111.T @ np.linalg.solve(g2 * np.eye(p11) - D1111 @ D1111.T,
                                                  D1112) - D1122
    else:
        Dh11 = -D1122
    E = np.eye(n) - (Y @ X) / g2
    cond_E = float(np.linalg.cond(E)) if n else 1.0
    if not np.isfinite(cond_E) or cond_E > 1e14:
        raise SolverError(
            "I - Y X / gamma^2 is singular at the design level",
            status="singular_Z", hint="increase backoff or gamma")
    Zm = np.linalg.inv(E) if n else E
    Bh1 = -Zm @ L2 + Zm @ (nrm.B2 + L12) @ Dh11
    C2F = nrm.C2 + F12
    AK = nrm.A + B @ F - Bh1 @ C2F
    CK = F2 - Dh11 @ C2F
    return AK, Bh1, CK, Dh11, cond_E


def _h2_solutions(nrm: _Normalized):
    """``(X2, Y2, F2, L2)`` of :func:`_h2_gains`, or None if a Riccati solve fails."""
    n, m11, p11 = nrm.n, nrm.m1 - nrm.p2, nrm.p1 - nrm.m2
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((nrm.m2, 0)), np.zeros(
            (0, nrm.p2))
    try:
        X2 = sla.solve_continuous_are(nrm.A, nrm.B2, nrm.C1.T @ nrm.C1, np.eye(nrm.m2),
                                      s=nrm.C1[p11:].T)
        Y2 = sla.solve_continuous_are(nrm.A.T, nrm.C2.T, nrm.B1 @ nrm.B1.T, np.eye(nrm.p2),
                                      s=nrm.B1[:, m11:])
    except (ValueError, np.linalg.LinAlgError):
        return None
    F2 = -(nrm.B2.T @ X2 + nrm.C1[p11:])
    L2 = -(Y2 @ nrm.C2.T + nrm.B1[:, m11:])
    return X2, Y2, F2, L2


def _h2_gains(nrm: _Normalized):
    """H2-optimal state-feedback and filter gains ``(F2, L2)`` of the normalised plant.

    With ``D12 = [0; I]`` and ``D21 = [0, I]`` ([ZDG96, Ch. 14])::

        F2 = −(B2ᵀX2 + D12ᵀC1),   L2 = −(Y2C2ᵀ + B1D21ᵀ),

    ``X2``, ``Y2`` the stabilising solutions of the H2 Riccati equations (with cross
    terms), so that ``A + B2F2`` and ``A + L2C2`` are stable. None if either solve fails.
    """
    sol = nrm.h2
    return None if sol is None else sol[2:]


def _h2_controller(nrm: _Normalized):
    """Stabilising H2 (LQG) controller of the normalised plant with D22 = 0, or None."""
    gains = _h2_gains(nrm)
    if gains is None:
        return None
    F2, L2 = gains
    AK = nrm.A + nrm.B2 @ F2 + L2 @ nrm.C2
    return AK, -L2, F2, np.zeros((nrm.m2, nrm.p2))


# ---------------------------------------------------------------------------------------
# Hankel (Nehari) lower bound
# ---------------------------------------------------------------------------------------
def _youla_blocks(nrm: _Normalized, F: np.ndarray, L: np.ndarray):
    """``(T11, T12, T21)`` as ``(A, B, C, D)`` tuples: the closed loops are affine in Q.

    For the normalised plant with ``D22 = 0`` and gains with ``A + B2F``, ``A + LC2``
    stable, the stabilising controllers (``u = K y``) are ``K = lft(J, Q)``, Q ∈ RH∞, with
    the Youla generator ([ZDG96, Thm 12.8]; ``F_l`` there is this positive-feedback lft)::

        J = [[A + B2F + LC2, −L, B2], [F, 0, I], [−C2, I, 0]],

    and then ``lft(P, K) = T11 + T12 Q T21`` ([ZDG96, Ch. 12]) with (state ``[x; e]``,
    ``e = x − x̂``, for T11 = lft(P, lft(J, 0)))::

        T11 = [[A + B2F, −B2F, B1], [0, A + LC2, B1 + LD21], [C1 + D12F, −D12F, D11]]
        T12 = (A + B2F, B2, C1 + D12F, D12),   T21 = (A + LC2, B1 + LD21, C2, D21).
    """
    A, B1, B2, C1, C2 = nrm.A, nrm.B1, nrm.B2, nrm.C1, nrm.C2
    D11, D12, D21 = nrm.D11, nrm.D12, nrm.D21
    n = nrm.n
    AF = A + B2 @ F
    AL = A + L @ C2
    BL = B1 + L @ D21
    CF = C1 + D12 @ F
    T11 = (
        np.block([[AF, -B2 @ F], [np.zeros((n, n)), AL]]),
        np.vstack([B1, BL]),
        np.hstack([CF, -D12 @ F]),
        D11,
    )
    T12 = (AF, B2, CF, D12)
    T21 = (AL, BL, C2, D21)
    return T11, T12, T21


def _series(G1, G2):
    """Realisation of the product ``G1·G2`` (``G2`` acts first) of ``(A, B, C, D)`` tuples."""
    A1, B1, C1, D1 = G1
    A2, B2, C2, D2 = G2
    A = np.block([[A1, B1 @ C2], [np.zeros((A2.shape[0], A1.shape[0])), A2]])
    B = np.vstack([B1 @ D2, B2])
    C = np.hstack([C1, D1 @ C2])
    return A, B, C, D1 @ D2


def _adjoint(G):
    """Realisation of ``G~(s) = G(−s)ᵀ``: ``(−Aᵀ, Cᵀ, −Bᵀ, Dᵀ)``."""
    A, B, C, D = G
    return -A.T, C.T, -B.T, D.T


def _hankel_bound(nrm: _Normalized) -> tuple[float, str]:
    """Nehari lower bound on γ_opt of the (regular) normalised problem: ``(value, reason)``.

    With the H2 gains ``F2``, ``L2`` (:func:`_h2_gains`) and ``D12ᵀD12 = I``,
    ``D21D21ᵀ = I``, the factors of :func:`_youla_blocks` are ``U = T12`` inner and
    ``V = T21`` co-inner ([ZDG96, Ch. 14]; checked numerically in the tests). For every
    stabilising K, since ``σ̄(U(jω)ᴴ) ≤ 1`` and ``σ̄(V(jω)ᴴ) ≤ 1``::

        ‖T11 + U Q V‖∞ ≥ ‖U~ (T11 + U Q V) V~‖∞ = ‖G + Q‖∞ ≥ dist(G, RH∞),
        G = U~ T11 V~ ∈ RL∞,

    and by Nehari's theorem ([Neh57]; [Fra87]; [ZDG96, Ch. 8]; [Glo84])
    ``dist(G, RH∞) = ‖Γ_{G₋}‖``, the Hankel norm of the antistable part ``G₋`` of G. The
    bound is exact for one-block problems (U and V square, i.e. ``p1 = m2`` and
    ``m1 = p2``), where ``U~`` and ``V~`` are unitary on the axis.

    Computation: G is realised as a product (4n states), split by an ordered real Schur
    form and a Sylvester equation into its stable and antistable parts; with
    ``(A₋, B₋, C₋)`` the latter, ``P = lyap(A₋, B₋B₋ᵀ)`` (``A₋P + PA₋ᵀ = B₋B₋ᵀ``),
    ``Q = lyap(A₋ᵀ, C₋ᵀC₋)`` and the bound is ``sqrt(λmax(PQ))``. ``nan`` (with the
    reason) when it is not available: H2 Riccati failure or relative residual above
    ``INNER_TOL`` (factors not inner to working accuracy), ``A + B2F2`` or ``A + L2C2``
    not stable, an eigenvalue of the realisation of G within ``1e-9·(1 + |λ|)`` of the
    axis (the split is then meaningless), or a linear-algebra failure — never a number
    that might not be a lower bound.
    """
    if nrm.n == 0:
        return 0.0, ""  # G is a constant matrix: no antistable part
    sol = nrm.h2
    if sol is None:
        return math.nan, "H2 Riccati equation failed"
    X2, Y2, F2, L2 = sol
    try:
        T11, U, V = _youla_blocks(nrm, F2, L2)
        for name, M in (("A + B2 F2", U[0]), ("A + L2 C2", V[0])):
            if not np.max(np.linalg.eigvals(M).real) < 0:
                return math.nan, f"{name} is not stable"
        # U inner ⇔ (with D12ᵀD12 = I and D12ᵀCU + B2ᵀX2 = 0, true by the definition of
        # F2) AUᵀX2 + X2AU + CUᵀCU = 0, which is the H2 Riccati equation; dually for V
        # (Vᵀ inner: AV Y2 + Y2 AVᵀ + BV BVᵀ = 0) [ZDG96, Ch. 13, inner functions]. Their
        # residuals, relative to the size of the terms that were added, say how inner the
        # factors are: above INNER_TOL the bound is not trusted.
        nrm2 = np.linalg.norm
        checks = (
            ("X2", U[0].T @ X2 + X2 @ U[0] + U[2].T @ U[2],
             2.0 * (nrm2(nrm.A, 2) + nrm2(nrm.B2, 2) * nrm2(F2, 2)) * nrm2(X2, 2)
             + (nrm2(nrm.C1, 2) + nrm2(F2, 2)) ** 2),
            ("Y2", V[0] @ Y2 + Y2 @ V[0].T + V[1] @ V[1].T,
             2.0 * (nrm2(nrm.A, 2) + nrm2(L2, 2) * nrm2(nrm.C2, 2)) * nrm2(Y2, 2)
             + (nrm2(nrm.B1, 2) + nrm2(L2, 2)) ** 2),
        )
        for name, res, scale in checks:
            rel = float(nrm2(res, 2) / scale) if scale > 0 else 0.0
            if not rel <= INNER_TOL:
                return math.nan, (f"H2 Riccati residual ({name}) {rel:.2g} > {INNER_TOL:g}: "
                                  "the Youla factors are not inner to working accuracy")
        Ag, Bg, Cg, _ = _series(_series(_adjoint(U), T11), _adjoint(V))
        if not (np.all(np.isfinite(Ag)) and np.all(np.isfinite(Bg))
                and np.all(np.isfinite(Cg))):
            return math.nan, "non-finite realisation of G"
        T, Z, sdim = sla.schur(Ag, output="real", sort="lhp")
        lam = np.linalg.eigvals(T)
        if np.any(np.abs(lam.real) <= 1e-9 * (1.0 + np.abs(lam))):
            return math.nan, "G has (numerically) imaginary-axis eigenvalues"
        Bt = Z.T @ Bg
        Ct = Cg @ Z
        k = sdim
        if k == Ag.shape[0]:
            return 0.0, ""  # no antistable part (not expected: U~, V~ are antistable)
        A11, A12, A22 = T[:k, :k], T[:k, k:], T[k:, k:]
        # A11 X − X A22 + A12 = 0 decouples: antistable part (A22, B̃2, C̃1 X + C̃2)
        X = sla.solve_sylvester(A11, -A22, -A12) if k else np.zeros((0, A22.shape[0]))
        Bm = Bt[k:]
        Cm = Ct[:, :k] @ X + Ct[:, k:]
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(Cm))):
            return math.nan, "stable/antistable split failed (Sylvester equation)"
        Pc = sla.solve_continuous_lyapunov(A22, Bm @ Bm.T)
        Qo = sla.solve_continuous_lyapunov(A22.T, Cm.T @ Cm)
        Pc = 0.5 * (Pc + Pc.T)
        Qo = 0.5 * (Qo + Qo.T)
        ev = np.linalg.eigvals(Pc @ Qo)
    except (ValueError, np.linalg.LinAlgError, sla.LinAlgError) as err:
        return math.nan, f"linear algebra failed ({err})"
    if not np.all(np.isfinite(ev)):
        return math.nan, "non-finite Gramians"
    return float(math.sqrt(max(float(np.max(ev.real)), 0.0))), ""


def _undo(nrm: _Normalized, AK, BK, CK, DK) -> ct.StateSpace:
    """Steps 5, 4, 3, 1 in reverse: loop shift, normalisation, scaling, bilinear map."""
    # loop shift: K = K0 (I + D22 K0)^{-1}
    M = np.eye(nrm.m2) + DK @ nrm.D22
    if np.linalg.cond(M) > 1e12:
        raise SolverError("loop shift failed: I + DK D22 is singular", status="ill_posed",
                          hint="change gamma or backoff slightly")
    Mi = np.linalg.inv(M)
    A2 = AK - BK @ nrm.D22 @ Mi @ CK
    B2 = BK @ (np.eye(nrm.p2) - nrm.D22 @ Mi @ DK)
    C2 = Mi @ CK
    D2 = Mi @ DK
    # normalisation: K = R12⁻¹ K̃ R21⁻¹ (state balancing does not touch u and y)
    left = nrm.R12inv
    right = nrm.R21inv
    K = statespace(A2, B2 @ right, left @ C2, left @ D2 @ right, 0)
    if nrm.discrete:
        K = bilinear_to_discrete(K, nrm.dt)
    return K


# ---------------------------------------------------------------------------------------
# Synthesis
# ---------------------------------------------------------------------------------------
def _check_options(gtol, backoff, gamma, regularize, max_iter) -> None:
    if not (0 < gtol < 0.1):
        raise ValueError(f"gtol must be in (0, 0.1), got {gtol}")
    if not (backoff >= 0 and math.isfinite(backoff)):
        raise ValueError(f"backoff must be >= 0, got {backoff}")
    if gamma is not None and not (gamma > 0 and math.isfinite(gamma)):
        raise ValueError(f"gamma must be positive and finite, got {gamma}")
    if regularize is not None and not (regularize > 0 and math.isfinite(regularize)):
        raise ValueError(f"regularize must be a positive number or None, got {regularize}")
    if int(max_iter) < 1:
        raise ValueError(f"max_iter must be >= 1, got {max_iter}")


def _gamma_opt(nrm: _Normalized, gtol: float, max_iter: int) -> dict[str, Any]:
    """Step 7: bracket and bisection. Returns the figures and the test at γ_opt."""
    d_bound = _parrott_d_bound(nrm)
    f_bound, f_freq = _frequency_parrott_bound(nrm.blocks())
    h_bound, h_reason = _hankel_bound(nrm)
    lo = max(d_bound, f_bound, 0.0 if math.isnan(h_bound) else h_bound)
    # upper end: a stabilising controller's exact closed-loop norm
    ub_source = "H2 controller"
    gamma_h2 = math.inf
    Kh2 = _h2_controller(nrm)
    if Kh2 is not None:
        try:
            CL = lft(nrm.plant_without_d22(), statespace(*Kh2, 0), nrm.p2, nrm.m2)
            gamma_h2 = float(hinf_norm(CL, tol=1e-8))
        except LmiGimcError:  # ill-posed loop or norm failure: fall back to doubling
            gamma_h2 = math.inf
    if math.isfinite(gamma_h2):
        hi = max(gamma_h2, lo) * (1.0 + 1e-3)
    else:
        ub_source = "doubling"
        hi = max(2.0 * lo, 1.0)
    t_hi = _test(nrm, hi)
    iterations = 1
    doublings = 0
    while not t_hi.ok:
        lo = max(lo, hi)  # a rejected γ is a lower bound (the theorem)
        doublings += 1
        if doublings > _MAX_DOUBLINGS:
            raise SolverError(
                f"no gamma passed the Riccati test up to {hi:.3g} ({_MAX_DOUBLINGS} "
                f"doublings); last reason: {t_hi.reason}",
                status="no_upper_bound",
                details={"last_gamma": hi, "reason": t_hi.reason},
                hint="check the plant scaling, or use method='lmi'",
            )
        hi *= 2.0
        t_hi = _test(nrm, hi)
        iterations += 1
    bracket = (lo, hi)
    bisections = 0
    while hi - lo > gtol * hi:
        if bisections >= max_iter:
            raise SolverError(
                f"gamma bisection did not reach gtol={gtol} in max_iter={max_iter} steps "
                f"(bracket [{lo:.10g}, {hi:.10g}])",
                status="max_iter", details={"lo": lo, "hi": hi},
                hint="increase max_iter or gtol",
            )
        mid = math.sqrt(lo * hi) if lo > 0 else 0.5 * hi
        t = _test(nrm, mid)
        bisections += 1
        if t.ok:
            hi, t_hi = mid, t
        else:
            lo = mid
    return {
        "gamma_opt": hi,
        "accuracy": hi - lo,
        "lower": lo,
        "test": t_hi,
        "bracket": bracket,
        "bisections": bisections,
        "iterations": iterations + bisections,
        "doublings": doublings,
        "lower_bound_parrott_d": d_bound,
        "lower_bound_parrott_frequency": f_bound,
        "lower_bound_frequency": f_freq,
        "lower_bound_hankel": h_bound,
        "lower_bound_hankel_reason": h_reason,
        "upper_bound_source": ub_source,
        "upper_bound_h2_norm": gamma_h2,
    }


def hinfsyn_riccati(
    P,
    nmeas: int,
    ncon: int,
    *,
    gtol: float = 1e-6,
    backoff: float = 0.01,
    gamma: float | None = None,
    regularize: float | None = None,
    max_iter: int = 200,
) -> Design:
    """H∞ synthesis by Glover–Doyle γ-iteration on two Riccati equations.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``; continuous or discrete
        (discrete through the norm-preserving bilinear transform, module docstring).
    nmeas, ncon : int
        Number of measurements y (last outputs) and controls u (last inputs).
    gtol : float
        Relative accuracy of γ_opt: the bisection stops when ``hi − lo ≤ gtol·hi``.
    backoff : float
        The controller is the central one at ``(1 + backoff)·γ_opt`` (same default as
        the LMI method).
    gamma : float, optional
        Design level instead of ``(1 + backoff)·γ_opt`` (γ_opt is still computed);
        :class:`InfeasibleError` if the Riccati test fails there.
    regularize : float, optional
        ε > 0: for a singular problem design for :func:`regularize_plant` ``(P, ε)`` and
        verify the controller on the original P (module docstring, "Regularisation").
        Ignored (with a note in ``info``) when P is regular.
    max_iter : int
        Cap on the bisection steps (:class:`SolverError` beyond).

    Returns
    -------
    Design
        ``method="riccati"``; ``controller`` (``u = K y``, positive feedback, same time
        base as P); ``gamma_opt`` (smallest γ that passed the test), ``gamma_opt_accuracy``
        (``hi − lo``), ``gamma_target``; ``gamma`` the exact closed-loop norm on P.
        ``info``: ``status``, ``solver``, ``compile_time`` (assumption checks, transforms
        and bounds), ``solve_time`` (γ iteration and controller), ``iterations``,
        ``bracket``, the lower bounds (``lower_bound_parrott_d``,
        ``lower_bound_parrott_frequency``, ``lower_bound_hankel``; the latter ``nan`` when
        not available, ``lower_bound_hankel_reason`` says why), ``upper_bound_source``,
        ``rho`` (ρ(X∞Y∞) at the target), ``cond_Z``, conditioning of the normalisation,
        ``regularized`` and ``note``. ``certificate``: ``X``, ``Y`` at the target (states
        of the normalised, balanced continuous plant), ``gamma``.

    Raises
    ------
    AssumptionError
        The problem is singular or not stabilisable (message names the assumption and
        the fix).
    InfeasibleError
        The requested ``gamma`` is below the optimum.
    SolverError
        Bisection cap reached, no upper bound found, or a degenerate controller formula.

    Examples
    --------
    >>> import control as ct
    >>> from lmi_gimc import mixed_sensitivity_plant
    >>> G = ct.tf([1], [1, 1])
    >>> P = mixed_sensitivity_plant(G, W1=ct.tf([1], [1, 0.1]), W2=ct.tf([0.1], [1]))
    >>> d = hinfsyn_riccati(P, 1, 1)
    >>> d.stable and d.gamma <= d.gamma_target
    True
    """
    _check_options(gtol, backoff, gamma, regularize, max_iter)
    t0 = time.perf_counter()
    P = as_statespace(P, name="P")
    partition(P, nmeas, ncon)
    note = None
    reg_used = None
    P_design = P
    if regularize is not None:
        failed = _riccati_failures(P, nmeas, ncon)
        if any(a.name in _D12_NAMES + _D21_NAMES for a in failed):
            P_design = regularize_plant(P, nmeas, ncon, regularize)
            reg_used = float(regularize)
            added = []
            if P_design.noutputs > P.noutputs:
                added.append(f"{ncon} output(s) eps*u appended to z")
            if P_design.ninputs > P.ninputs:
                added.append(f"{nmeas} input(s) w_eps entering y as eps*w_eps")
            note = (
                f"regularised with eps={regularize:g} ({'; '.join(added)}): the controller "
                f"was designed for the perturbed plant P_eps and verified on the original P; "
                f"gamma_opt is gamma_opt(P_eps), an upper bound on the infimum of P"
            )
        else:
            note = "regularize ignored: the problem is regular"
    nrm = _prepare(P_design, nmeas, ncon, regularized=reg_used is not None)
    t1 = time.perf_counter()
    g = _gamma_opt(nrm, gtol, int(max_iter))
    gamma_opt = g["gamma_opt"]
    if gamma is None:
        target = (1.0 + backoff) * gamma_opt
        t_target = _test(nrm, target) if backoff > 0 else g["test"]
        if not t_target.ok:
            raise SolverError(
                f"the Riccati test failed at the design level {target:.6g} although it "
                f"passed at gamma_opt={gamma_opt:.6g}: {t_target.reason}",
                status="nonmonotone", hint="change backoff slightly")
    else:
        target = float(gamma)
        t_target = _test(nrm, target)
        if not t_target.ok:
            raise InfeasibleError(
                f"no stabilising controller achieves gamma={target:.6g}: the optimum is "
                f"gamma_opt={gamma_opt:.6g} (±{g['accuracy']:.2g}); Riccati test: "
                f"{t_target.reason}",
                status="infeasible", hint=f"use gamma > {gamma_opt:.6g}")
    AK, BK, CK, DK, cond_Z = _central_controller(nrm, t_target)
    K = _undo(nrm, AK, BK, CK, DK)
    t2 = time.perf_counter()
    info = {
        "status": "optimal",
        "solver": "scipy.linalg.schur (ordered real Schur, Hamiltonian stable subspace)",
        "compile_time": t1 - t0,
        "solve_time": t2 - t1,
        "iterations": g["iterations"],
        "bisections": g["bisections"],
        "doublings": g["doublings"],
        "gtol": gtol,
        "backoff": backoff if gamma is None else None,
        "bracket": g["bracket"],
        "lower_bound_parrott_d": g["lower_bound_parrott_d"],
        "lower_bound_parrott_frequency": g["lower_bound_parrott_frequency"],
        "lower_bound_hankel": g["lower_bound_hankel"],
        "lower_bound_hankel_reason": g["lower_bound_hankel_reason"],
        "upper_bound_source": g["upper_bound_source"],
        "upper_bound_h2_norm": g["upper_bound_h2_norm"],
        "rho": t_target.rho,
        "rho_over_gamma2": t_target.rho / target**2,
        "cond_Z": cond_Z,
        "cond_D12": nrm.cond_D12,
        "cond_D21": nrm.cond_D21,
        "riccati_diagnostics": t_target.diag,
        "transform": ("bilinear z=(1+s)/(1-s), balanced, normalised" if nrm.discrete
                      else "balanced, normalised"),
        "regularized": reg_used,
        "note": note,
    }
    certificate = {"X": t_target.X, "Y": t_target.Y, "gamma": target}
    return Design.from_controller(
        "riccati", P, nmeas, ncon, K,
        gamma_opt=gamma_opt,
        gamma_opt_accuracy=g["accuracy"],
        gamma_target=target,
        info=info,
        certificate=certificate,
    )


@dataclass(frozen=True)
class RegularizedGamma:
    """One row of :func:`regularized_gamma_sequence`."""

    eps: float
    #: γ_opt of the perturbed plant P_ε: an upper bound on the original infimum
    gamma_opt: float
    gamma_opt_accuracy: float
    #: exact norm on the ORIGINAL plant of the controller designed at (1+backoff)·γ_opt(ε)
    gamma_verified: float
    stable: bool


def regularized_gamma_sequence(
    P,
    nmeas: int,
    ncon: int,
    eps=(1e-1, 1e-2, 1e-3, 1e-4),
    *,
    gtol: float = 1e-6,
    backoff: float = 0.01,
    max_iter: int = 200,
) -> list[RegularizedGamma]:
    """γ_opt of the regularised problem for a sequence of ε, to see the limit ε → 0.

    Each ε gives a :func:`hinfsyn_riccati` design with ``regularize=ε``. Since the
    perturbed closed loops contain the original one, every ``gamma_opt`` is an upper bound
    on the infimum of P and, for the nested perturbations of :func:`regularize_plant`, the
    sequence is non-increasing as ε decreases (up to ``gtol``); its limit is the infimum
    when the regularisation cures every failed assumption. ``gamma_verified`` is the
    exact norm of each design on the original plant.

    Returns
    -------
    list of RegularizedGamma, in the order of ``eps``.
    """
    rows = []
    for e in eps:
        d = hinfsyn_riccati(P, nmeas, ncon, gtol=gtol, backoff=backoff, regularize=float(e),
                            max_iter=max_iter)
        rows.append(RegularizedGamma(float(e), d.gamma_opt, float(d.gamma_opt_accuracy),
                                     d.gamma, d.stable))
    return rows
