"""Glover–Doyle (DGKF) γ-iteration on two Riccati equations: the library's own reference.

Pure numpy/scipy, bounded in time (every loop has a cap), and explicit about when the
theory does not apply: a singular problem raises :class:`AssumptionError` naming the
failed assumption and the fix. ``docs/riccati.md`` gives the derivations, the numerical
decisions and the measurements behind them.

Method
------
Partition ``P`` as (w, u) -> (z, y), controller ``u = K y`` (positive feedback), closed
loop ``lft(P, K)``; ``m1 = dim w``, ``m2 = dim u``, ``p1 = dim z``, ``p2 = dim y``.

1. *Discrete time*: the plant is mapped to continuous time by Tustin's bilinear map
   (:mod:`lmi_gimc.bilinear`, ``α = 2/dt``), which preserves stability and every closed-loop
   norm; the controller is mapped back.
2. *Assumptions* A1–A5 of :mod:`lmi_gimc.assumptions`; a failure raises
   :class:`AssumptionError` (unless ``regularize`` is given).
3. *Scaling* (diagonal state similarity) and *normalisation* of ``D12``, ``D21`` by SVDs to
   ``[0; I]`` and ``[0, I]``; *loop shift* for ``D22 ≠ 0``. Each is undone on the
   controller.
4. *γ test* — Theorem 17.1 of [ZDG96] (the general case of [GD88]): a stabilising K with
   ``‖lft(P, K)‖∞ < γ`` exists iff γ exceeds the ``D11`` (Parrott) bound, the X and Y
   Riccati equations have stabilising solutions ``X, Y ⪰ 0`` and ``ρ(XY) < γ²``. The
   equations are solved by :func:`lmi_gimc.synthesis.care.solve_care`, which first removes
   the stable modes the equation cannot see (e.g. the slow pole of a performance weight
   in the filter equation), so their near-axis Hamiltonian eigenvalues cannot corrupt
   the decision.
5. *γ search*: a safeguarded secant or inverse quadratic iteration on the margins of the
   test (``1 − ρ/γ²``, the smallest singular values of the Riccati bases, the squared
   axis distances: each tends to zero linearly at its own boundary) as functions of
   ``γ⁻²`` (the Riccati data are affine in it when D11 = 0), bracketed by γ that
   failed and γ that passed, with bisection when it stalls, until
   ``hi − lo ≤ gtol·hi``. ``gamma_opt`` is the smallest γ that passed,
   ``gamma_opt_accuracy = hi − lo``.
6. *Controller*: the central controller at ``(1 + backoff)·γ_opt``, verified by the exact
   norm of the closed loop. A γ at which a central controller is built and verified is
   feasible whatever the test said: a delivered norm below the bracket widens the stated
   accuracy down to it, and a level whose controller fails verification is raised until
   one verifies.

References
----------
[ZDG96] K. Zhou, J. C. Doyle and K. Glover, *Robust and Optimal Control*, Prentice Hall,
1996, Chapter 17, Theorem 17.1.
[GD88] K. Glover and J. C. Doyle, "State-space formulae for all stabilizing controllers
that satisfy an H∞-norm bound and relations to risk sensitivity", Systems & Control
Letters 11 (1988) 167–172.
[Neh57] Z. Nehari, "On bounded bilinear forms", Annals of Mathematics 65 (1957) 153–162.
[Fra87] B. A. Francis, *A Course in H∞ Control Theory*, LNCIS 88, Springer, 1987.
[Glo84] K. Glover, "All optimal Hankel-norm approximations of linear multivariable systems
and their L∞-error bounds", Int. J. Control 39 (1984) 1115–1193.
[SLC89] M. G. Safonov, D. J. N. Limebeer and R. Y. Chiang, "Simplifying the H∞ theory via
loop-shifting, matrix-pencil and descriptor concepts", Int. J. Control 50 (1989)
2467–2488.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla

from ..assumptions import Assumption, failed_assumptions
from ..bilinear import bilinear_to_continuous, bilinear_to_discrete, tustin_alpha
from ..errors import (
    AssumptionError,
    InfeasibleError,
    LmiGimcError,
    OptionError,
    SolverError,
    SystemError_,
    VerificationError,
)
from ..norms import hinf_norm, hinf_norm_below, sigma_max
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
from .care import CareSolution, Deflation, care_residual, solve_care
from .certificates import Certificate, CertificateCheck
from .result import Design, verify_controller

__all__ = [
    "hinfsyn_riccati",
    "riccati_feasible",
    "gamma_lower_bound",
    "regularize_plant",
    "regularized_gamma_sequence",
    "RegularizedGamma",
    "RiccatiCertificate",
    "continuous_equivalent",
    "bilinear_to_continuous",
    "bilinear_to_discrete",
    "INNER_TOL",
]

#: relative H2 Riccati residual above which the Hankel bound is not used (U, V not inner)
INNER_TOL = 1e-9
#: cap on the doublings of the upper end of the γ bracket
_MAX_DOUBLINGS = 60
#: cap on the levels tried above the design level when a controller fails verification
_MAX_RAISES = 8
_EPS = float(np.finfo(float).eps)
#: sigma_min(X₁) within this fraction of LAPACK's error bound ε‖H‖_F/sep of the stable
#: basis is taken as rounding (the bound is pessimistic: docs/riccati.md, "Honest bracket")
SIGMA_FLOOR = 1.0
#: relative step above γ_opt of the controller whose verified norm bounds the optimum
PROBE_STEP = 1e-6
#: relative room above the probe's level, and above the largest σ̄ a failed probe test
#: found, for its second test
PROBE_MISS = 1e-7


def continuous_equivalent(P) -> tuple[ct.StateSpace, float]:
    """``(Pc, α)``: P itself (α = 0) or its Tustin equivalent (:mod:`lmi_gimc.bilinear`)."""
    P = as_statespace(P, name="P")
    if is_continuous(P):
        return P, 0.0
    alpha = tustin_alpha(P.dt)
    return bilinear_to_continuous(P, alpha), alpha


# ---------------------------------------------------------------------------------------
# Assumptions and regularisation
# ---------------------------------------------------------------------------------------
def _riccati_failures(P, nmeas: int, ncon: int) -> list[Assumption]:
    """Failed assumptions of the Riccati method, judged on the continuous equivalent."""
    return failed_assumptions(continuous_equivalent(P)[0], nmeas, ncon, needed_by="riccati")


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
        raise OptionError(f"eps must be a positive finite number, got {eps}")
    if which not in ("auto", "D12", "D21", "both"):
        raise OptionError(f"which must be 'auto', 'D12', 'D21' or 'both', got {which!r}")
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
    alpha: float = 0.0       # bilinear map of a discrete plant (0: continuous)
    #: the last deflation basis of each Riccati equation, reused while it holds
    deflations: dict[str, Deflation] = field(default_factory=dict)
    #: the γ tests made so far, by γ (a level tested twice is tested once)
    tests: dict[float, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @cached_property
    def x_data(self):
        """``(A, B, C1, D1•)`` of the X equation."""
        return (self.A, np.hstack([self.B1, self.B2]), self.C1,
                np.hstack([self.D11, self.D12]))

    @cached_property
    def y_data(self):
        """``(Aᵀ, Cᵀ, B1ᵀ, D•1ᵀ)`` of the Y equation (the X equation of the dual)."""
        return (self.A.T, np.vstack([self.C1, self.C2]).T, self.B1.T,
                np.vstack([self.D11, self.D21]).T)

    @cached_property
    def x_products(self):
        """:func:`_products` of the X equation's data."""
        return _products(*self.x_data)

    @cached_property
    def y_products(self):
        """:func:`_products` of the Y equation's data."""
        return _products(*self.y_data)

    @cached_property
    def c1_scale(self) -> float:
        """``‖C1‖²``: the size of the X equation's Q before cancellation."""
        return max(float(np.linalg.norm(self.C1, 2)) ** 2, np.finfo(float).tiny)

    @cached_property
    def b1_scale(self) -> float:
        """``‖B1‖²``: the size of the Y equation's Q before cancellation."""
        return max(float(np.linalg.norm(self.B1, 2)) ** 2, np.finfo(float).tiny)

    @cached_property
    def parrott(self) -> float:
        """Condition (i)'s bound (:func:`_parrott_d_bound`), computed once."""
        return _parrott_d_bound(self)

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
    Pc, alpha = continuous_equivalent(P)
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
        alpha=alpha,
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
    b = partition(continuous_equivalent(P)[0], nmeas, ncon)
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
def _hamiltonian(A, B, C1, D1, gamma: float, mw: int, products=None):
    """``(Â, R, Q)`` of the X equation ``ÂᵀX + XÂ + XRX + Q = 0`` of [ZDG96, Thm 17.1].

    ``D1 = [D11, D12]`` (rows of z), ``B = [B1, B2]``, ``mw`` the number of w columns;
    with ``R̄ = D1ᵀD1 − diag(γ²I, 0)``: ``Â = A − B R̄⁻¹ D1ᵀC1``, ``R = −B R̄⁻¹ Bᵀ``,
    ``Q = C1ᵀ(I − D1 R̄⁻¹ D1ᵀ)C1``. The Y equation is the same on the dual data. ``R̄`` is
    invertible above the Parrott bound (condition (i)). ``products``: those of
    :func:`_products` for this data, computed once per equation.
    """
    n = A.shape[0]
    DtD, rhs, CtC, CtD = products if products is not None else _products(A, B, C1, D1)
    Rbar = DtD.copy()
    w = np.arange(mw)
    Rbar[w, w] -= gamma**2
    sol = np.linalg.solve(Rbar, rhs)
    RiS, RiB = sol[:, :n], sol[:, n:]
    Ahat = A - B @ RiS
    R = -B @ RiB
    Q = CtC - CtD @ RiS
    return Ahat, 0.5 * (R + R.T), 0.5 * (Q + Q.T)


def _products(A, B, C1, D1):
    """The γ-independent products of :func:`_hamiltonian`: ``(D1ᵀD1, [D1ᵀC1, Bᵀ], C1ᵀC1,
    C1ᵀD1)``."""
    return D1.T @ D1, np.hstack([D1.T @ C1, B.T]), C1.T @ C1, C1.T @ D1


@dataclass
class _Test:
    """Outcome of the γ test: feasibility, the condition that failed and the margins.

    ``margins`` holds what is computable at this γ: ``"X"``, ``"Y"`` (signed ``1/λ`` of
    the largest eigenvalue of the scaled Riccati solution: through zero where it escapes
    to infinity), ``"rho"`` (``1 − ρ(XY)/γ²``, signed) and, on the feasible side,
    ``"X axis"``, ``"Y axis"`` (squared distance of the Hamiltonian's spectrum from the
    axis). Each tends to zero linearly in γ at its own boundary. ``failed`` names the
    margin of the failed condition (``""`` when feasible, ``"D11"`` for condition (i)).
    ``certain`` is False for an outcome that rounding alone can cause: ``R̄`` singular
    in floating point, a meeting on the imaginary axis with no measurable gap. An
    uncertain failure is not a sound lower bound, an uncertain pass not a sound upper
    bound.
    """

    ok: bool
    reason: str
    gamma: float
    failed: str = ""
    certain: bool = True
    X: np.ndarray | None = None
    Y: np.ndarray | None = None
    rho: float = math.nan
    margins: dict[str, float] = field(default_factory=dict)
    diag: dict[str, Any] = field(default_factory=dict)


def _care_diag(s: CareSolution) -> dict[str, Any]:
    return {"sigma_min": s.sigma_min, "axis_distance": s.axis_distance,
            "cond_X1": s.cond_x1, "deflated": s.deflated, "margin": s.margin,
            "subspace_error": s.subspace_error}


def _solve_side(nrm: _Normalized, side: str, gamma: float):
    """The X (``side="X"``) or Y equation at γ: ``(solution or None, reason, care)``."""
    data, mw, q_scale, prod = ((nrm.x_data, nrm.m1, nrm.c1_scale, nrm.x_products)
                               if side == "X" else
                               (nrm.y_data, nrm.p1, nrm.b1_scale, nrm.y_products))
    try:
        h = _hamiltonian(*data, gamma, mw, prod)
    except np.linalg.LinAlgError:
        return None, "R is singular", None
    s = solve_care(*h, q_scale=q_scale, deflation=nrm.deflations.get(side))
    nrm.deflations[side] = s.deflation
    return s.X, s.reason, s


def _side_margins(side: str, s: CareSolution | None, margins: dict[str, float]) -> str:
    """Record the margins of one equation; return the key its failure is measured by."""
    if s is None:
        return side
    if math.isfinite(s.margin):
        margins[side] = s.margin
    if math.isfinite(s.axis_margin):
        margins[f"{side} axis"] = s.axis_margin
    return f"{side} axis" if "imaginary axis" in s.reason else side


def _side_certain(s: CareSolution | None, passed: bool) -> bool:
    """Is the outcome of one equation beyond rounding?

    A meeting on the imaginary axis is sure when the axis margin is measurably nonzero
    (a gap between the eigenvalues on the axis, or a distance from it); the sign of the
    solution when ``sigma_min(X₁)`` exceeds ``SIGMA_FLOOR`` times the error bound of the
    stable basis it comes from.
    """
    if s is None:
        return False
    axis_clear = not (math.isfinite(s.axis_margin) and s.axis_margin == 0.0)
    if "imaginary axis" in s.reason or "dimension" in s.reason:
        return axis_clear
    if s.X is not None and not math.isfinite(s.subspace_error):
        return True  # nothing left to solve after deflation
    sign_clear = not s.sigma_min <= SIGMA_FLOOR * s.subspace_error
    return sign_clear and (axis_clear or not passed)


def _test(nrm: _Normalized, gamma: float) -> _Test:
    """Conditions (i)–(iv) of [ZDG96, Thm 17.1] at γ on the normalised plant, D22 = 0
    (made once per γ: :attr:`_Normalized.tests`)."""
    gamma = float(gamma)
    if gamma not in nrm.tests:
        nrm.tests[gamma] = _new_test(nrm, gamma)
    return nrm.tests[gamma]


def _new_test(nrm: _Normalized, gamma: float) -> _Test:
    if not (gamma > 0 and math.isfinite(gamma)):
        return _Test(False, "gamma must be positive and finite", gamma, "D11")
    dbound = nrm.parrott
    if gamma <= dbound:
        return _Test(False, f"condition (i): gamma <= D11 (Parrott) bound {dbound:.6g}",
                     gamma, "D11")
    margins: dict[str, float] = {}
    X, why, sx = _solve_side(nrm, "X", gamma)
    key = _side_margins("X", sx, margins)
    diag = {"X": {} if sx is None else _care_diag(sx)}
    if X is None:
        return _Test(False, f"condition (ii), X-Riccati: {why}", gamma, key,
                     _side_certain(sx, False), margins=margins, diag=diag)
    Y, why, sy = _solve_side(nrm, "Y", gamma)
    key = _side_margins("Y", sy, margins)
    diag["Y"] = {} if sy is None else _care_diag(sy)
    if Y is None:
        return _Test(False, f"condition (iii), Y-Riccati: {why}", gamma, key,
                     _side_certain(sy, False), X=X, margins=margins, diag=diag)
    zero = not (X.any() and Y.any())
    rho = 0.0 if zero else float(np.max(np.abs(np.linalg.eigvals(X @ Y))))
    margins["rho"] = 1.0 - rho / gamma**2
    if not rho < gamma**2:
        return _Test(False, f"condition (iv): rho(X Y) = {rho:.6g} >= gamma^2 = "
                     f"{gamma**2:.6g}", gamma, "rho", True, X, Y, rho, margins, diag)
    sure = _side_certain(sx, True) and _side_certain(sy, True)
    return _Test(True, "", gamma, "", sure, X, Y, rho, margins, diag)


def riccati_feasible(P, nmeas: int, ncon: int, gamma: float):
    """The γ test alone: does a stabilising K with ``‖lft(P, K)‖∞ < γ`` exist?

    Conditions (i)–(iv) of [ZDG96, Thm 17.1] (module docstring, step 4) on the
    continuous, balanced and normalised equivalent of P.

    Returns
    -------
    (bool, str, dict)
        Feasibility, the reason for infeasibility (``""`` when feasible), and data:
        ``X``, ``Y`` (Riccati solutions in the state coordinates of the normalised,
        balanced continuous plant, None when not computed), ``rho`` = ρ(X∞Y∞),
        ``diagnostics`` (per equation: ``sigma_min``, ``axis_distance``, ``cond_X1``,
        ``deflated``, ``residual``) and ``margins``.

    Raises
    ------
    AssumptionError
        If an assumption of the Riccati method fails (the test would be meaningless).
    """
    nrm = _prepare(P, nmeas, ncon)
    t = _test(nrm, gamma)
    return t.ok, t.reason, {"X": t.X, "Y": t.Y, "rho": t.rho, "diagnostics": t.diag,
                            "margins": t.margins}


# ---------------------------------------------------------------------------------------
# The γ search
# ---------------------------------------------------------------------------------------
@dataclass
class _Search:
    """Result of :func:`_gamma_search`: the bracket ``[lower, gamma_opt]`` and its tests.

    ``lower`` is the largest γ that failed the test for a reason rounding cannot cause
    (or the Parrott bound, or 0): a sound lower bound. ``upper`` is the smallest γ that
    passed it beyond rounding (``inf`` if none): a sound upper bound."""

    gamma_opt: float
    lower: float
    test: _Test
    iterations: int
    doublings: int
    bracket: tuple[float, float]
    upper_start: float
    upper: float = math.inf
    note: str = ""


def _gamma_of(s: float) -> float:
    """γ of the interpolation variable ``s = γ⁻²`` (``inf`` for ``s ≤ 0``)."""
    return s ** -0.5 if s > 0 else math.inf


def _secant(a: _Test, b: _Test, key: str) -> float | None:
    """Root of the line through the margin ``key`` at two tests, in ``s = γ⁻²`` (the
    Riccati data are affine in it when D11 = 0), or None if flat/missing."""
    ma, mb = a.margins.get(key), b.margins.get(key)
    if ma is None or mb is None or ma == mb or not (math.isfinite(ma) and math.isfinite(mb)):
        return None
    sa, sb = a.gamma ** -2, b.gamma ** -2
    return _gamma_of(sb - mb * (sa - sb) / (ma - mb))


def _inverse_quadratic(tests: list[_Test], key: str) -> float | None:
    """γ where the quadratic through three ``(margin, γ⁻²)`` points meets margin 0 (None
    if two margins coincide)."""
    m = [t.margins[key] for t in tests]
    s = [t.gamma ** -2 for t in tests]
    if len(set(m)) < 3 or not all(math.isfinite(v) for v in m):
        return None
    r = 0.0
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        r += s[i] * m[j] * m[k] / ((m[i] - m[j]) * (m[i] - m[k]))
    return _gamma_of(r)


def _feasible_side_root(feasible: list[_Test]) -> float | None:
    """Largest root of the margins extrapolated from the two lowest feasible tests: the
    first boundary met when γ decreases."""
    if len(feasible) < 2:
        return None
    b, a = sorted(feasible, key=lambda t: t.gamma)[:2]
    roots = []
    for key in b.margins:
        r = _secant(a, b, key)
        if r is not None and r < b.gamma and b.margins[key] < a.margins[key]:
            roots.append(r)
    return max(roots) if roots else None


def _bisect(lo: float, hi: float) -> float:
    """Midpoint of the bracket: geometric when it spans a factor above 4, ``hi/10`` from 0."""
    if lo <= 0:
        return 0.1 * hi
    return math.sqrt(lo * hi) if hi > 4 * lo else 0.5 * (lo + hi)


def _candidate(lo_t: _Test | None, hi_t: _Test, history: list[_Test],
               feasible: list[_Test]) -> float | None:
    """Where the failed condition's margin crosses zero: inverse quadratic interpolation
    through the last three tests that measure it, else the secant through the last two,
    else regula falsi on the bracket, else the feasible side."""
    key = lo_t.failed if lo_t is not None else ""
    if key and key in lo_t.margins and key in hi_t.margins:
        last = [t for t in history if key in t.margins][-3:]
        r = _inverse_quadratic(last, key) if len(last) == 3 else None
        if r is None or not lo_t.gamma < r < hi_t.gamma:
            r = _secant(last[-2], last[-1], key) if len(last) >= 2 else None
        if r is not None and lo_t.gamma < r < hi_t.gamma:
            return r
        m_lo, m_hi = min(lo_t.margins[key], 0.0), max(hi_t.margins[key], 0.0)
        if m_hi > m_lo:
            s_lo, s_hi = lo_t.gamma ** -2, hi_t.gamma ** -2
            return _gamma_of(s_lo - m_lo * (s_hi - s_lo) / (m_hi - m_lo))
    return _feasible_side_root(feasible)


def _next_gamma(lo: float, hi: float, lo_t, hi_t, history, feasible, gtol: float,
                stalled: bool) -> float:
    """The next γ to test: a root estimate inside the bracket, a bisection when stalled.

    Until a γ has failed, the step undershoots the feasible-side prediction by 5 % so
    that a bracket forms; the second test, midway between the first feasible γ and the
    lower end, either forms the bracket or starts the secant.
    Inside the bracket the root estimate is kept ``0.45·gtol·hi`` from either end, so a
    root next to an end is bracketed to the tolerance by the next test.
    """
    push = 0.45 * gtol * hi
    if len(feasible) < 2 and lo_t is None:
        return lo + 0.5 * (hi - lo)
    r = _candidate(lo_t, hi_t, history, feasible)
    if lo_t is None:
        # each pass in a row at least squares the step: 0.8, 0.64, 0.41, then 0.25·hi
        step = max(0.8 ** (2 ** max(len(feasible) - 2, 0)), 0.25)
        g = max(min(0.95 * r, step * hi), 0.25 * hi) if r is not None and r < hi else lo
        return g if g > lo else _bisect(lo, hi)  # γ ≤ lo is known to fail
    if stalled or r is None or not (lo <= r <= hi):
        return _bisect(lo, hi)
    return min(max(r, lo + push), hi - push)


def _upper_start(nrm: _Normalized, lo: float) -> float:
    """A γ the test should pass: 1.05 × the H2 controller's closed-loop peak on a grid."""
    Kh2 = _h2_controller(nrm)
    peak = 0.0
    if Kh2 is not None:
        CL = lft(nrm.plant_without_d22(), statespace(*Kh2, 0), nrm.p2, nrm.m2)
        A, B, C, D = ss_matrices(CL)
        lam = np.abs(np.linalg.eigvals(A)) if A.size else np.ones(1)
        lam = lam[lam > 0] if np.any(lam > 0) else np.ones(1)
        w = np.logspace(math.log10(lam.min()) - 1, math.log10(lam.max()) + 1, 24)
        with np.errstate(all="ignore"):
            peak = float(np.nanmax(sigma_max(A, B, C, D, np.concatenate([[0.0], w]))))
        peak = max(peak, float(np.linalg.norm(D, 2)))
    if not (math.isfinite(peak) and peak > 0):
        peak = 1.0
    return max(1.05 * peak, 1.01 * lo)


def _feasible_upper(nrm: _Normalized, lo: float):
    """Double from :func:`_upper_start` until the test passes: ``(hi, test, lo, count)``."""
    hi = _upper_start(nrm, lo)
    t = _test(nrm, hi)
    doublings = 0
    while not t.ok:
        lo = max(lo, hi)  # a rejected γ is a lower bound (the theorem)
        doublings += 1
        if doublings > _MAX_DOUBLINGS:
            raise SolverError(
                f"no gamma passed the Riccati test up to {hi:.3g} ({_MAX_DOUBLINGS} "
                f"doublings); last reason: {t.reason}", status="no_upper_bound",
                details={"last_gamma": hi, "reason": t.reason},
                hint="check the plant scaling, or use method='lmi'")
        hi *= 2.0
        t = _test(nrm, hi)
    return hi, t, lo, doublings


def _gamma_search(nrm: _Normalized, gtol: float, max_iter: int) -> _Search:
    """Step 5 of the module docstring: shrink ``[lo, hi]`` until ``hi − lo ≤ gtol·hi``.

    The search stops early when ``hi`` falls below ``1e-7`` of the first feasible γ or
    below ``1e-7·‖D1•‖`` (where ``γ²`` no longer resolves against ``D1•ᵀD1•``): the
    optimum is then reported as ``hi`` with the accuracy reaching down to the sound
    lower end.
    """
    sound = _parrott_d_bound(nrm)
    hi, hi_t, lo, doublings = _feasible_upper(nrm, sound)
    sound = lo
    start, bracket = hi, (lo, hi)
    floor = 1e-7 * max(start, float(np.linalg.norm(nrm.x_data[3], 2)))
    lo_t, history, feasible, slow = None, [hi_t], [hi_t], 0
    steps = 0
    while hi - lo > gtol * hi and hi > floor:
        if steps >= max_iter:
            raise SolverError(
                f"gamma search did not reach gtol={gtol} in max_iter={max_iter} steps "
                f"(bracket [{lo:.10g}, {hi:.10g}])", status="max_iter",
                details={"lo": lo, "hi": hi}, hint="increase max_iter or gtol")
        width = hi - lo
        g = _next_gamma(lo, hi, lo_t, hi_t, history, feasible, gtol, slow >= 3)
        t = _test(nrm, g)
        steps += 1
        history.append(t)
        if t.ok:
            hi, hi_t = g, t
            feasible.append(t)
        else:
            lo, lo_t = g, t
            sound = g if t.certain else sound
        slow = slow + 1 if hi - lo > 0.5 * width else 0
    upper = min((t.gamma for t in feasible if t.certain), default=math.inf)
    return _Search(hi, sound, hi_t, steps + doublings + 1, doublings, bracket, start, upper)


def _certify(nrm: _Normalized, search: _Search, gtol: float, reach: float,
             skip: float = 0.0, pass_floor: float = 0.0) -> _Search:
    """Widen the bracket to outcomes beyond rounding: tests at ``γ_opt(1 ∓ δ)``, δ growing
    tenfold from ``10·gtol`` up to ``reach``, until a sure failure below and a sure pass
    (or a verified norm, already in ``search.upper``) above; tests are made only where
    the search's own ends are uncertain. Below, δ starts at ``skip``, if larger; above,
    at ``pass_floor`` (a pass below it is not taken as an upper bound)."""
    g0, lower, upper, extra = search.gamma_opt, search.lower, search.upper, 0
    for sign in (-1.0, 1.0):
        # above, a pass below pass_floor would not count: start at it
        delta = max(10.0 * gtol, skip if sign < 0 else pass_floor / g0 - 1.0)
        while delta <= reach and (g0 - lower if sign < 0 else upper - g0) > delta * g0:
            t = _test(nrm, g0 * (1.0 + sign * delta))
            extra += 1
            if t.certain and not t.ok:
                lower = max(lower, t.gamma)
            elif t.certain and t.ok and t.gamma >= pass_floor:
                upper = min(upper, t.gamma)
            delta *= 10.0
    return replace(search, lower=lower, upper=upper, iterations=search.iterations + extra)


# ---------------------------------------------------------------------------------------
# Controllers
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Generator:
    """``M∞`` of [ZDG96, Thm 17.1]: every controller with ``‖Tzw‖∞ < γ`` is
    ``lft(M∞, Q)`` with ``Q`` stable, ``‖Q‖∞ < γ``; ``Q = 0`` is the central one.
    ``M∞ = [[A, B1, B2], [C1, D11, D12], [C2, D21, 0]]`` (normalised plant, D22 = 0)."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    cond_Z: float

    def controller(self, q: np.ndarray | None = None):
        """``(AK, BK, CK, DK)`` of ``lft(M∞, q)`` for a constant ``q`` (None: central)."""
        if q is None:
            return self.A, self.B1, self.C1, self.D11
        return (self.A + self.B2 @ q @ self.C2, self.B1 + self.B2 @ q @ self.D21,
                self.C1 + self.D12 @ q @ self.C2, self.D11 + self.D12 @ q @ self.D21)


def _d11_blocks(nrm: _Normalized):
    p11, m11 = nrm.p1 - nrm.m2, nrm.m1 - nrm.p2
    D = nrm.D11
    return D[:p11, :m11], D[:p11, m11:], D[p11:, :m11], D[p11:, m11:]


def _hat_factors(nrm: _Normalized, g2: float):
    """``(D̂11, D̂12, D̂21)`` of [ZDG96, Thm 17.1] (D̂12, D̂21 by Cholesky factors)."""
    D1111, D1112, D1121, D1122 = _d11_blocks(nrm)
    m2, p2 = nrm.m2, nrm.p2
    if D1111.size:
        G1 = g2 * np.eye(D1111.shape[1]) - D1111.T @ D1111
        G2 = g2 * np.eye(D1111.shape[0]) - D1111 @ D1111.T
        Dh11 = -D1121 @ D1111.T @ np.linalg.solve(G2, D1112) - D1122
        M12 = np.eye(m2) - D1121 @ np.linalg.solve(G1, D1121.T)
        M21 = np.eye(p2) - D1112.T @ np.linalg.solve(G2, D1112)
    else:
        Dh11, M12, M21 = -D1122, np.eye(m2) - D1121 @ D1121.T / g2, (
            np.eye(p2) - D1112.T @ D1112 / g2)
    return Dh11, np.linalg.cholesky(M12), np.linalg.cholesky(M21).T


def _generator(nrm: _Normalized, t: _Test) -> _Generator:
    """The controller generator ``M∞`` at the γ of the passed test ``t``."""
    g2 = t.gamma**2
    X, Y = t.X, t.Y
    n, m1, p1 = nrm.n, nrm.m1, nrm.p1
    p11, m11 = p1 - nrm.m2, m1 - nrm.p2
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
    Dh11, Dh12, Dh21 = _hat_factors(nrm, g2)
    E = np.eye(n) - (Y @ X) / g2
    cond_E = float(np.linalg.cond(E)) if n else 1.0
    if not np.isfinite(cond_E) or cond_E > 1e14:
        raise SolverError("I - Y X / gamma^2 is singular at the design level",
                          status="singular_Z", hint="increase backoff or gamma")
    Zm = np.linalg.inv(E) if n else E
    Bh1 = -Zm @ L2 + Zm @ (nrm.B2 + L12) @ Dh11
    C2F = nrm.C2 + F12
    return _Generator(A=nrm.A + B @ F - Bh1 @ C2F, B1=Bh1, B2=Zm @ (nrm.B2 + L12) @ Dh12,
                      C1=F2 - Dh11 @ C2F, C2=-Dh21 @ C2F, D11=Dh11, D12=Dh12, D21=Dh21,
                      cond_Z=cond_E)


def _central_controller(nrm: _Normalized, t: _Test):
    """Central controller ``(AK, BK, CK, DK, cond_Z)`` of [ZDG96, Thm 17.1]."""
    g = _generator(nrm, t)
    return (*g.controller(), g.cond_Z)


def _h2_solutions(nrm: _Normalized):
    """``(X2, Y2, F2, L2)`` of :func:`_h2_gains`, or None if a Riccati solve fails.

    The H2 equations are the γ → ∞ limits of the X and Y equations (no w columns, no z
    rows of the dual), solved by :func:`lmi_gimc.synthesis.care.solve_care`.
    """
    n = nrm.n
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((nrm.m2, 0)), np.zeros(
            (0, nrm.p2))
    hx = _hamiltonian(nrm.A, nrm.B2, nrm.C1, nrm.D12, 1.0, 0)
    hy = _hamiltonian(nrm.A.T, nrm.C2.T, nrm.B1.T, nrm.D21.T, 1.0, 0)
    sx = solve_care(*hx, q_scale=nrm.c1_scale)
    sy = solve_care(*hy, q_scale=nrm.b1_scale)
    if sx.X is None or sy.X is None:
        return None
    X2, Y2 = sx.X, sy.X
    p11, m11 = nrm.p1 - nrm.m2, nrm.m1 - nrm.p2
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


def _inner_residuals(nrm: _Normalized, sol, U, V) -> str:
    """Why the Youla factors are not inner to working accuracy ("" when they are).

    U inner ⇔ (with ``D12ᵀD12 = I`` and ``D12ᵀC_U + B2ᵀX2 = 0``, true by the definition
    of F2) ``A_UᵀX2 + X2A_U + C_UᵀC_U = 0``, the H2 Riccati equation; dually for V
    [ZDG96, Ch. 13]. Their residuals, relative to the size of the terms added, say how
    inner the factors are.
    """
    X2, Y2, F2, L2 = sol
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
            return (f"H2 Riccati residual ({name}) {rel:.2g} > {INNER_TOL:g}: the Youla "
                    "factors are not inner to working accuracy")
    return ""


def _antistable_hankel_norm(Ag, Bg, Cg) -> tuple[float, str]:
    """Hankel norm of the antistable part of ``(Ag, Bg, Cg)``: balanced, split by an
    ordered Schur form and a Sylvester equation, then ``sqrt(λmax(PQ))``."""
    if not (np.all(np.isfinite(Ag)) and np.all(np.isfinite(Bg)) and np.all(np.isfinite(Cg))):
        return math.nan, "non-finite realisation of G"
    _, (sc, _) = sla.matrix_balance(Ag, permute=False, separate=True)
    Ag, Bg, Cg = Ag * sc[None, :] / sc[:, None], Bg / sc[:, None], Cg * sc[None, :]
    T, Z, k = sla.schur(Ag, output="real", sort="lhp")
    lam = np.linalg.eigvals(T)
    if np.any(np.abs(lam.real) <= 1e-9 * (1.0 + np.abs(lam))):
        return math.nan, "G has (numerically) imaginary-axis eigenvalues"
    if k == Ag.shape[0]:
        return 0.0, ""
    Bt, Ct = Z.T @ Bg, Cg @ Z
    A11, A12, A22 = T[:k, :k], T[:k, k:], T[k:, k:]
    # A11 X − X A22 + A12 = 0 decouples: antistable part (A22, B̃2, C̃1 X + C̃2)
    X = sla.solve_sylvester(A11, -A22, -A12) if k else np.zeros((0, A22.shape[0]))
    Bm, Cm = Bt[k:], Ct[:, :k] @ X + Ct[:, k:]
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(Cm))):
        return math.nan, "stable/antistable split failed (Sylvester equation)"
    Pc = sla.solve_continuous_lyapunov(A22, Bm @ Bm.T)
    Qo = sla.solve_continuous_lyapunov(A22.T, Cm.T @ Cm)
    ev = np.linalg.eigvals(0.5 * (Pc + Pc.T) @ (0.5 * (Qo + Qo.T)))
    if not np.all(np.isfinite(ev)):
        return math.nan, "non-finite Gramians"
    return float(math.sqrt(max(float(np.max(ev.real)), 0.0))), ""


def _hankel_bound(nrm: _Normalized) -> tuple[float, str]:
    """Nehari lower bound on γ_opt of the (regular) normalised problem: ``(value, reason)``.

    With the H2 gains (:func:`_h2_gains`) the factors of :func:`_youla_blocks` are
    ``U = T12`` inner and ``V = T21`` co-inner, so for every stabilising K::

        ‖T11 + U Q V‖∞ ≥ ‖U~ (T11 + U Q V) V~‖∞ = ‖G + Q‖∞ ≥ dist(G, RH∞),
        G = U~ T11 V~ ∈ RL∞,

    and by Nehari's theorem ([Neh57]; [Fra87]; [ZDG96, Ch. 8]; [Glo84])
    ``dist(G, RH∞)`` is the Hankel norm of the antistable part of G; exact for one-block
    problems (``p1 = m2``, ``m1 = p2``). ``nan`` with the reason when it is not
    available (H2 failure, factors not inner to ``INNER_TOL``, unstable gains, a
    near-axis eigenvalue of G, a linear-algebra failure, or a value above ``‖T11‖∞``,
    which bounds the distance from above): never a number that might not be a bound.
    """
    if nrm.n == 0:
        return 0.0, ""  # G is a constant matrix: no antistable part
    sol = nrm.h2
    if sol is None:
        return math.nan, "H2 Riccati equation failed"
    try:
        T11, U, V = _youla_blocks(nrm, sol[2], sol[3])
        for name, M in (("A + B2 F2", U[0]), ("A + L2 C2", V[0])):
            if not np.max(np.linalg.eigvals(M).real) < 0:
                return math.nan, f"{name} is not stable"
        why = _inner_residuals(nrm, sol, U, V)
        if why:
            return math.nan, why
        Ag, Bg, Cg, _ = _series(_series(_adjoint(U), T11), _adjoint(V))
        value, why = _antistable_hankel_norm(Ag, Bg, Cg)
    except (ValueError, np.linalg.LinAlgError, sla.LinAlgError) as err:
        return math.nan, f"linear algebra failed ({err})"
    if why:
        return math.nan, why
    cap = float(hinf_norm(statespace(*T11, 0)))
    if not value <= cap * (1.0 + 1e-6):
        return math.nan, f"computed value {value:.6g} exceeds ‖T11‖∞ = {cap:.6g}"
    return value, ""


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
        K = bilinear_to_discrete(K, nrm.dt, nrm.alpha)
    return K


# ---------------------------------------------------------------------------------------
# Certificate
# ---------------------------------------------------------------------------------------
class RiccatiCertificate(Certificate):
    """``X``, ``Y`` and ``gamma`` of the delivered level, in the coordinates of the
    normalised, balanced continuous equivalent of P that :meth:`check` rebuilds from P.

    :meth:`check` re-evaluates conditions (i)–(iv) of [ZDG96, Thm 17.1] with these
    matrices: the relative residuals of both Riccati equations (at most ``1e-8``), their
    smallest eigenvalues (at least ``−1e-8·‖·‖``) and ``ρ(XY)/γ²`` (below 1).
    """

    def check(self, P, nmeas: int, ncon: int) -> CertificateCheck:
        nrm = _prepare(P, nmeas, ncon)
        X, Y, gamma = self["X"], self["Y"], float(self["gamma"])
        if X.shape != (nrm.n, nrm.n) or Y.shape != (nrm.n, nrm.n):
            return CertificateCheck(False, {}, "X, Y do not fit this plant")
        figures = {"gamma": gamma, "parrott_margin": gamma - _parrott_d_bound(nrm)}
        for name, data, mw, M, qs in (("X", nrm.x_data, nrm.m1, X, nrm.c1_scale),
                                      ("Y", nrm.y_data, nrm.p1, Y, nrm.b1_scale)):
            A, R, Q = _hamiltonian(*data, gamma, mw)
            figures[f"residual_{name}"] = care_residual(A, R, Q, M, qs)
            ev = np.linalg.eigvalsh(0.5 * (M + M.T)) if nrm.n else np.zeros(1)
            figures[f"min_eig_{name}"] = float(ev[0]) / max(float(np.max(np.abs(ev))), 1e-300)
        rho = float(np.max(np.abs(np.linalg.eigvals(X @ Y)))) if nrm.n else 0.0
        figures["rho_over_gamma2"] = rho / gamma**2
        ok = (figures["parrott_margin"] > 0 and figures["rho_over_gamma2"] < 1
              and all(figures[f"residual_{k}"] <= 1e-8 for k in "XY")
              and all(figures[f"min_eig_{k}"] >= -1e-8 for k in "XY"))
        return CertificateCheck(bool(ok), figures)


# ---------------------------------------------------------------------------------------
# Synthesis
# ---------------------------------------------------------------------------------------
def _check_options(gtol, backoff, gamma, regularize, max_iter) -> None:
    if not (0 < gtol < 0.1):
        raise OptionError(f"gtol must be in (0, 0.1), got {gtol}")
    if not (backoff >= 0 and math.isfinite(backoff)):
        raise OptionError(f"backoff must be >= 0, got {backoff}")
    if gamma is not None and not (gamma > 0 and math.isfinite(gamma)):
        raise OptionError(f"gamma must be positive and finite, got {gamma}")
    if regularize is not None and not (regularize > 0 and math.isfinite(regularize)):
        raise OptionError(f"regularize must be a positive number or None, got {regularize}")
    if int(max_iter) < 1:
        raise OptionError(f"max_iter must be >= 1, got {max_iter}")


def _design_plant(P, nmeas: int, ncon: int, regularize):
    """``(P_design, eps or None, note)``: P, or its regularisation when it is singular."""
    if regularize is None:
        return P, None, None
    failed = _riccati_failures(P, nmeas, ncon)
    if not any(a.name in _D12_NAMES + _D21_NAMES for a in failed):
        return P, None, "regularize ignored: the problem is regular"
    P_eps = regularize_plant(P, nmeas, ncon, regularize)
    added = []
    if P_eps.noutputs > P.noutputs:
        added.append(f"{ncon} output(s) eps*u appended to z")
    if P_eps.ninputs > P.ninputs:
        added.append(f"{nmeas} input(s) w_eps entering y as eps*w_eps")
    note = (f"regularised with eps={regularize:g} ({'; '.join(added)}): the controller "
            "was designed for the perturbed plant P_eps and verified on the original P; "
            "gamma_opt is gamma_opt(P_eps), an upper bound on the infimum of P")
    return P_eps, float(regularize), note


@dataclass
class _Delivered:
    """The verified controller and the level it was designed for."""

    K: ct.StateSpace
    target: float
    test: _Test
    cond_Z: float
    verification: dict[str, Any]
    raises: int


def _acceptable(v: dict[str, Any], target: float) -> bool:
    return bool(v["stable"] and v["gamma"] <= target * (1.0 + 1e-6))


def _deliver(P, nmeas: int, ncon: int, nrm: _Normalized, search: _Search, gamma,
             backoff: float) -> _Delivered:
    """Step 6: the central controller at the design level, raised until it verifies."""
    if gamma is not None:
        target = float(gamma)
        t = _test(nrm, target)
        if not t.ok:
            raise InfeasibleError(
                f"no stabilising controller achieves gamma={target:.6g}: the optimum is "
                f"gamma_opt={search.gamma_opt:.6g} (±{search.gamma_opt - search.lower:.2g});"
                f" Riccati test: {t.reason}", status="infeasible",
                hint=f"use gamma > {search.gamma_opt:.6g}")
        K, cond_Z = _controller(nrm, t)
        v = verify_controller(P, K, nmeas, ncon)
        if not _acceptable(v, target):
            raise VerificationError(
                f"the central controller at gamma={target:.6g} fails verification (stable "
                f"{v['stable']}, exact norm {v['gamma']:.6g})", status="unverified",
                hint="choose a gamma further above gamma_opt")
        return _Delivered(K, target, t, cond_Z, v, 0)
    target = (1.0 + backoff) * search.gamma_opt
    step = max(backoff, 1e-3)
    last = ""
    for raises in range(_MAX_RAISES):
        t = _test(nrm, target)
        if t.ok:
            try:
                K, cond_Z = _controller(nrm, t)
                v = verify_controller(P, K, nmeas, ncon)
                if _acceptable(v, target):
                    return _Delivered(K, target, t, cond_Z, v, raises)
                last = f"stable {v['stable']}, exact norm {v['gamma']:.6g}"
            except LmiGimcError as err:
                last = str(err)
        else:
            last = t.reason
        target *= 1.0 + step
        step *= 4.0
    raise VerificationError(
        f"no central controller verified between (1 + backoff)·gamma_opt and {target:.6g} "
        f"(gamma_opt={search.gamma_opt:.6g}); last: {last}", status="unverified",
        hint="use method='lmi'")


def _controller(nrm: _Normalized, t: _Test):
    """The central controller on the original plant, ``(K, cond_Z)``.

    Two central controllers cannot be mapped back: for a discrete plant, one with a pole
    at the bilinear map's ``s = α`` (a discrete pole at infinity: not causal); for a
    plant with ``D22 ≠ 0``, one whose ``I + DK·D22`` is singular (it inverts the plant at
    infinite frequency, as the optimum of a biproper plant without a W2 does). A small
    constant ``Q`` of the generator (``‖Q‖ = 1 % or 10 % of γ``, so the loop stays
    below γ) moves it off.
    """
    gen = _generator(nrm, t)
    last: LmiGimcError | None = None
    for frac in (0.0, 1e-2, -1e-2, 1e-1, -1e-1):
        q = frac * t.gamma * np.eye(nrm.m2, nrm.p2) if frac else None
        try:
            return _undo(nrm, *gen.controller(q)), gen.cond_Z
        except SystemError_ as err:
            if not nrm.discrete:
                raise
            last = err
        except SolverError as err:
            if err.status != "ill_posed":
                raise
            last = err
    raise SolverError(f"no controller of the generator at gamma={t.gamma:.6g} maps back to "
                      f"the plant for any Q tried; last: {last}", status="not_causal"
                      if isinstance(last, SystemError_) else "ill_posed",
                      hint="use method='lmi'")


def _probe(P, nmeas: int, ncon: int, nrm: _Normalized, level: float, lower: float) -> float:
    """A verified bound on the norm of the central controller at ``level``:
    ``level·(1 + PROBE_MISS)`` when the loop is stable with norm below that and not below
    ``lower·(1 − 1e-9)`` (:func:`hinf_norm_below` at both; the room covers the rounding
    by which a central controller misses its own level); when the norm is above it, the
    σ̄ found there times ``1 + PROBE_MISS`` if the norm is below that (a second test);
    else the exact norm (``inf`` if none)."""
    t = _test(nrm, level)
    if not t.ok:
        return math.inf
    try:
        K = _controller(nrm, t)[0]
        CL = lft(P, K, nmeas, ncon)
        bound = level * (1.0 + PROBE_MISS)
        below, attained = hinf_norm_below(CL, bound)
        floor = lower * (1.0 - 1e-9)
        if below and (attained >= floor or not hinf_norm_below(CL, floor)[0]):
            return bound
        if not below and math.isfinite(attained):
            top = attained * (1.0 + PROBE_MISS)
            if hinf_norm_below(CL, top)[0]:
                return top
        v = verify_controller(P, K, nmeas, ncon)
    except LmiGimcError:
        return math.inf
    return float(v["gamma"]) if v["stable"] else math.inf


def _bracket(P, nmeas: int, ncon: int, nrm: _Normalized, search: _Search,
             delivered_norm: float, gtol: float) -> _Search:
    """The search's bracket made sound: a controller verified just above γ_opt bounds
    the optimum above; one verified below a failure shows the test's data off by more
    than its margins (rounding in the bilinear map, balancing, normalisation), and the
    lower end then moves below it by twice that offset. When the probe's controller
    misses its own level by a relative δ, passes of the test within δ above γ_opt are
    not taken as upper bounds, nor are any below the probe's level."""
    level = search.gamma_opt * (1.0 + PROBE_STEP)
    probe = _probe(P, nmeas, ncon, nrm, level, search.lower)
    verified = min(delivered_norm, probe)
    # passes below the probe's level, or closer above γ_opt than the probe's miss of its
    # own level (the scale of rounding in the test), are no evidence of feasibility: next
    # to γ_opt a pass that looks sure can be wrong (docs/riccati.md, draw 100142)
    miss = max(probe / level - 1.0, 0.0) if math.isfinite(probe) else 0.0
    pass_floor = max(search.gamma_opt * (1.0 + miss), level)
    upper = min(search.upper if search.upper >= pass_floor else math.inf, verified)
    search = _certify(nrm, replace(search, upper=upper), gtol, 0.1, pass_floor=pass_floor)
    if verified < search.lower * (1.0 - 1e-9):
        skip = 2.0 * (search.gamma_opt - verified) / verified
        floor = max(_parrott_d_bound(nrm), _frequency_parrott_bound(nrm.blocks())[0])
        note = (f"a verified controller reached {verified:.6g}, below the failure of the "
                f"Riccati test at {search.lower:.6g}: the lower end of the stated accuracy "
                f"is a failure {skip:.2g} (relative) further below, or a sound bound")
        search = replace(search, gamma_opt=verified, lower=min(floor, verified), note=note)
        search = _certify(nrm, search, gtol, 0.1, skip, pass_floor)
    return search


def _accuracy(search: _Search, floor: float):
    """``(gamma_opt, accuracy, note)``: the optimum lies in ``[lower, upper]`` of the
    bracket of :func:`_bracket`; the accuracy is at least ``floor`` relative (the
    rounding of the maps to the test's coordinates)."""
    lower, upper = search.lower, search.upper
    g = min(max(search.gamma_opt, lower), upper)
    return g, max(abs(g - lower), abs(upper - g), floor * g), search.note or None


def _info(search, delivered, nrm, t_start, t_split, reg_used, note, gtol, backoff):
    t = delivered.test
    return {
        "status": "optimal",
        "solver": "scipy (deflated Hamiltonian, ordered real Schur)",
        "compile_time": t_split - t_start,
        "solve_time": time.perf_counter() - t_split - delivered.verification["verify_time"],
        "iterations": search.iterations,
        "doublings": search.doublings,
        "gtol": gtol,
        "backoff": backoff,
        "bracket": search.bracket,
        "upper_start": search.upper_start,
        "level_raises": delivered.raises,
        "rho": t.rho,
        "rho_over_gamma2": t.rho / delivered.target**2,
        "cond_Z": delivered.cond_Z,
        "cond_D12": nrm.cond_D12,
        "cond_D21": nrm.cond_D21,
        "riccati_diagnostics": t.diag,
        "transform": ("Tustin bilinear map, balanced, normalised" if nrm.discrete
                      else "balanced, normalised"),
        "regularized": reg_used,
        "note": note,
    }


def hinfsyn_riccati(P, nmeas: int, ncon: int, *, gtol: float = 1e-9, backoff: float = 0.01,
                    gamma: float | None = None, regularize: float | None = None,
                    max_iter: int = 200) -> Design:
    """H∞ synthesis by Glover–Doyle γ-iteration on two Riccati equations.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``; continuous or discrete
        (discrete through the norm-preserving bilinear map, module docstring).
    nmeas, ncon : int
        Number of measurements y (last outputs) and controls u (last inputs).
    gtol : float
        Relative accuracy of γ_opt: the search stops when ``hi − lo ≤ gtol·hi``.
    backoff : float
        The controller is the central one at ``(1 + backoff)·γ_opt`` (raised in steps
        when that controller fails verification; ``info["level_raises"]`` counts them).
    gamma : float, optional
        Design level instead of ``(1 + backoff)·γ_opt`` (γ_opt is still computed);
        :class:`InfeasibleError` if the Riccati test fails there.
    regularize : float, optional
        ε > 0: for a singular problem design for :func:`regularize_plant` ``(P, ε)`` and
        verify the controller on the original P. Ignored (with a note) when P is regular.
    max_iter : int
        Cap on the search steps (:class:`SolverError` beyond).

    Returns
    -------
    Design
        ``gamma_opt`` (smallest γ that passed the test) with ``gamma_opt_accuracy`` (down
        to the sound lower end of the bracket), ``gamma_target``, ``gamma`` (the exact
        closed-loop norm on P); ``info`` (timings, ``iterations``, ``bracket``, ``rho``,
        ``cond_Z``, ``riccati_diagnostics``, ``regularized``, ``note``); ``certificate``
        (``X``, ``Y`` at the target, in the normalised coordinates).

    Raises
    ------
    AssumptionError
        The problem is singular or not stabilisable (the message names the assumption).
    InfeasibleError
        The requested ``gamma`` is below the optimum.
    SolverError
        Search cap reached, no upper bound, or no verified controller.

    Examples
    --------
    >>> import control as ct
    >>> from lmi_gimc import mixed_sensitivity_plant
    >>> P = mixed_sensitivity_plant(ct.tf([1], [1, 1]), W1=ct.tf([1], [1, 0.1]),
    ...                             W2=ct.tf([0.1], [1]))
    >>> d = hinfsyn_riccati(P, 1, 1)
    >>> d.stable and d.gamma <= d.gamma_target
    True
    """
    _check_options(gtol, backoff, gamma, regularize, max_iter)
    t0 = time.perf_counter()
    P = as_statespace(P, name="P")
    partition(P, nmeas, ncon)
    P_design, reg_used, note = _design_plant(P, nmeas, ncon, regularize)
    nrm = _prepare(P_design, nmeas, ncon, regularized=reg_used is not None)
    t1 = time.perf_counter()
    search = _gamma_search(nrm, gtol, int(max_iter))
    delivered = _deliver(P, nmeas, ncon, nrm, search, gamma, backoff)
    # the bracket is on P_design's optimum: a norm verified on P bounds it only if equal
    norm = delivered.verification["gamma"] if reg_used is None else math.inf
    search = _bracket(P_design, nmeas, ncon, nrm, search, norm, gtol)
    gamma_opt, accuracy, acc_note = _accuracy(search, 10.0 * gtol)
    note = "; ".join(x for x in (note, acc_note) if x) or None
    info = _info(search, delivered, nrm, t0, t1, reg_used, note, gtol,
                 backoff if gamma is None else None)
    certificate = RiccatiCertificate({"X": delivered.test.X, "Y": delivered.test.Y,
                                      "gamma": delivered.target})
    return Design.from_controller(
        "riccati", P, nmeas, ncon, delivered.K, gamma_opt=gamma_opt,
        gamma_opt_accuracy=accuracy, gamma_target=delivered.target, info=info,
        certificate=certificate, verification=delivered.verification)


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
