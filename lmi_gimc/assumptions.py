"""Checks of the standard H∞ assumptions, each reported by name with its meaning.

For a generalized plant ``P`` partitioned as (w, u) -> (z, y) the Glover–Doyle (Riccati)
solution needs

A1  (A, B2) stabilisable and (C2, A) detectable — otherwise no controller stabilises P;
A2  D12 full column rank — every control direction is penalised at high frequency;
A3  D21 full row rank — every measurement is corrupted by some exogenous input;
A4  [[A − jωI, B2], [C1, D12]] full column rank for all real ω — P12 has no zeros on the
    imaginary axis;
A5  [[A − jωI, B1], [C2, D21]] full row rank for all real ω — P21 has no zeros on the
    imaginary axis.

A1 is necessary for any method. A2–A5 are needed by the Riccati formulas only: when one
fails the problem is *singular*; the LMI method still computes the infimum, which is then
in general not attained (the controllers approaching it have poles running to infinity
or cancelling on the axis).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .systems import balance_states, is_continuous, partition

__all__ = ["Assumption", "check_assumptions", "failed_assumptions"]


@dataclass(frozen=True)
class Assumption:
    """Outcome of one assumption check."""

    name: str          #: short identifier, e.g. "D12 full column rank"
    holds: bool
    detail: str        #: what was measured
    meaning: str       #: what a failure means for the design ("" when it holds)
    needed_by: str     #: "all" or "riccati"

    def __str__(self) -> str:
        mark = "ok  " if self.holds else "FAIL"
        text = f"[{mark}] {self.name}: {self.detail}"
        if not self.holds:
            text += f" — {self.meaning}"
        return text


def _rank(M: np.ndarray, rtol: float) -> int:
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > rtol * max(1.0, s[0])))


def _unstable_modes_ok(A, B, continuous: bool, rtol: float, dual: bool) -> tuple[bool, list]:
    """PBH test on the modes outside the open stability region."""
    lam = np.linalg.eigvals(A)
    n = A.shape[0]
    bad = []
    for l in lam:
        outside = l.real >= -rtol if continuous else abs(l) >= 1 - rtol
        if not outside:
            continue
        M = np.hstack([A - l * np.eye(n), B]) if not dual else np.vstack([A - l * np.eye(n), B])
        if _rank(M, 1e-9) < n:
            bad.append(complex(l))
    return (not bad), bad


def _axis_zeros(A, B, C, D, continuous: bool, tall: bool, rtol: float) -> list[complex]:
    """Zeros of the Rosenbrock pencil on the stability boundary.

    For a tall (or square) pencil the zeros are among the generalized eigenvalues of a
    random square-down; each candidate on the boundary is confirmed on the full pencil by
    its smallest singular value.
    """
    n = A.shape[0]
    if not tall:  # wide pencil: transpose
        A, B, C, D = A.T, C.T, B.T, D.T
    p, m = D.shape
    if n == 0 or p < m:
        return []
    rng = np.random.default_rng(0)
    W = np.linalg.qr(rng.standard_normal((p, m)))[0]
    M = np.block([[A, B], [W.T @ C, W.T @ D]])
    N = np.block([[np.eye(n), np.zeros((n, m))], [np.zeros((m, n)), np.zeros((m, m))]])
    with np.errstate(all="ignore"):
        z = sla.eigvals(M, N)
    z = z[np.isfinite(z)]
    boundary = [zi for zi in z if ((abs(zi.real) <= 1e-7 * max(1.0, abs(zi))) if continuous
                                   else (abs(abs(zi) - 1) <= 1e-7))]
    if not boundary:
        return []
    full = np.block([[A, B], [C, D]])
    E = np.block([[np.eye(n), np.zeros((n, m))], [np.zeros((p, n)), np.zeros((p, m))]])
    scale = max(1.0, np.linalg.norm(full, 2))
    return [complex(zi) for zi in boundary
            if np.linalg.svd(full - zi * E, compute_uv=False)[-1] <= rtol * scale]


def check_assumptions(P, nmeas: int, ncon: int, *, rtol: float = 1e-9,
                      only_needed_by_all: bool = False) -> list[Assumption]:
    """Check the H∞ assumptions A1–A5 on ``P``; return one :class:`Assumption` per test.

    ``rtol`` is the relative tolerance of the rank decisions (singular values below
    ``rtol·max(1, σ_max)`` count as zero). ``only_needed_by_all=True`` checks only the
    assumptions every method needs (stabilisability and detectability; the LMI method
    checks these before each design, and skips the axis-zero tests, ~1 ms).

    Examples
    --------
    >>> import control as ct
    >>> from lmi_gimc import mixed_sensitivity_plant
    >>> G = ct.tf([9000], [1, 30, 700, 1000])
    >>> P = mixed_sensitivity_plant(G, W1=ct.tf([1], [1, 1]), W3=ct.tf([1, 1], [1, 100]))
    >>> [a.name for a in check_assumptions(P, 1, 1) if not a.holds]
    ['D12 full column rank']
    """
    b = balance_states(partition(P, nmeas, ncon))[0]  # rank tests on a scaled realisation
    cont = is_continuous(P)
    out: list[Assumption] = []

    ok, bad = _unstable_modes_ok(b.A, b.B2, cont, rtol, dual=False)
    out.append(Assumption(
        "(A, B2) stabilisable", ok,
        "all unstable modes controllable" if ok else f"uncontrollable unstable modes {bad}",
        "no controller can stabilise these modes of P: fix the plant or weights (an "
        "unstable weight, or a weight on a signal the control cannot reach)", "all"))
    ok, bad = _unstable_modes_ok(b.A.T, b.C2.T, cont, rtol, dual=False)
    out.append(Assumption(
        "(C2, A) detectable", ok,
        "all unstable modes observable" if ok else f"unobservable unstable modes {bad}",
        "these unstable modes of P are invisible to the measurement; no controller can "
        "stabilise them", "all"))
    if only_needed_by_all:
        return out

    r12 = _rank(b.D12, rtol)
    ok = r12 == b.nu
    out.append(Assumption(
        "D12 full column rank", ok, f"rank D12 = {r12} of {b.nu} columns",
        "D12 rank deficient (e.g. D12 = 0): no penalty on the control signal at high "
        "frequency; the problem is singular, the infimum is not attained (optimal "
        "controllers have poles running to infinity); Riccati formulas do not apply — use "
        "method='lmi', add a W2 penalty, or regularise", "riccati"))
    r21 = _rank(b.D21, rtol)
    ok = r21 == b.ny
    out.append(Assumption(
        "D21 full row rank", ok, f"rank D21 = {r21} of {b.ny} rows",
        "D21 rank deficient: some measurement is noise-free at high frequency; the "
        "problem is singular, the infimum is not attained; Riccati formulas do not "
        "apply — use method='lmi' or add measurement noise / regularise", "riccati"))

    z12 = _axis_zeros(b.A, b.B2, b.C1, b.D12, cont, tall=True, rtol=rtol)
    out.append(Assumption(
        "P12 has no zeros on the stability boundary", not z12,
        "none found" if not z12 else f"zeros at {z12}",
        "P12 loses rank on the imaginary axis (e.g. an integrator in a weight that the "
        "control cannot cancel): the infimum is not attained; shift the weight's pole "
        "slightly into the left half plane", "riccati"))
    z21 = _axis_zeros(b.A, b.B1, b.C2, b.D21, cont, tall=False, rtol=rtol)
    out.append(Assumption(
        "P21 has no zeros on the stability boundary", not z21,
        "none found" if not z21 else f"zeros at {z21}",
        "P21 loses rank on the imaginary axis: the infimum is not attained; move the "
        "offending pole/zero of the weights or plant off the axis", "riccati"))
    return out


def failed_assumptions(P, nmeas: int, ncon: int, *, needed_by: str | None = None,
                       rtol: float = 1e-9) -> list[Assumption]:
    """The assumptions of :func:`check_assumptions` that fail (optionally only those
    needed by ``"all"`` methods or by ``"riccati"``)."""
    return [a for a in check_assumptions(P, nmeas, ncon, rtol=rtol)
            if not a.holds and (needed_by is None or a.needed_by in (needed_by, "all"))]
