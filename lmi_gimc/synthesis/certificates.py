"""Certificates: the data a design's claim rests on, and a check from the plant alone.

:class:`Certificate` is the base (a read-only mapping with :meth:`Certificate.check`);
:class:`BoundedRealCertificate` proves ``‖lft(P, K)‖∞ ≤ γ_r < γ`` by the bounded-real
lemma. A stable closed loop ``(A, B, C, D)`` has ``‖·‖∞ ≤ γ_r`` iff ``R = γ_r²I − DᵀD ≻ 0``
and the Riccati equation

    continuous:  AᵀX + XA + CᵀC + N R⁻¹ Nᵀ = 0,            N = XB + CᵀD
    discrete:    AᵀXA − X + CᵀC + N R̃⁻¹ Nᵀ = 0,  R̃ = R − BᵀXB ≻ 0,  N = AᵀXB + CᵀD

has a stabilising solution ``X ⪰ 0`` (``A + B R⁻¹Nᵀ``, resp. ``A + B R̃⁻¹Nᵀ``, stable).
:func:`bounded_real_certificate` solves it at ``γ_r`` midway between the loop's exact norm
and the level to certify; :meth:`BoundedRealCertificate.check` rebuilds the loop from
``P`` and ``K`` and re-evaluates every condition with the stored ``X``: the relative
residual (at most ``RESIDUAL_TOL``), the smallest eigenvalue of ``X`` (at least
``−RESIDUAL_TOL`` relative), ``R`` (or ``R̃``) positive definite, ``A`` and the Riccati
loop stable, and ``γ_r`` below the level.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..systems import as_statespace, is_continuous, is_stable, lft, ss_matrices, statespace
from .care import solve_care

__all__ = ["Certificate", "CertificateCheck", "BoundedRealCertificate",
           "bounded_real_certificate", "RESIDUAL_TOL"]

#: relative residual and eigenvalue tolerance of the check (the rule RiccatiCertificate
#: also uses: rounding of the products on closed loops with cond(A) up to ~1e12)
RESIDUAL_TOL = 1e-8



@dataclass(frozen=True)
class CertificateCheck:
    """Outcome of :meth:`Certificate.check`: ``ok`` and the figures it was decided on."""

    ok: bool
    figures: dict[str, float]
    detail: str = ""


class Certificate(Mapping):
    """The data a method's claim rests on (read like a mapping: ``cert["X"]``), and
    :meth:`check`, which re-verifies it from the plant alone.

    The base class holds data without a check of its own; each method that can re-verify
    its claim from its data subclasses it.
    """

    def __init__(self, data: Mapping[str, Any] | None = None):
        self._data = dict(data or {})

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({sorted(self._data)})"

    def check(self, P, nmeas: int, ncon: int) -> CertificateCheck:
        """Re-verify the claim from ``P``; the base class has no check to offer."""
        return CertificateCheck(False, {}, "this method's certificate has no check")



def _terms(A, B, C, D, X, gamma: float, continuous: bool):
    """``(relative residual, smallest eigenvalue of R or R̃ (relative), gain R⁻¹Nᵀ)``."""
    nrm = np.linalg.norm
    R = gamma**2 * np.eye(B.shape[1]) - D.T @ D
    if continuous:
        N, base = X @ B + C.T @ D, A.T @ X + X @ A + C.T @ C
        scale = 2 * nrm(A) * nrm(X) + nrm(C) ** 2
    else:
        R = R - B.T @ X @ B
        N, base = A.T @ X @ B + C.T @ D, A.T @ X @ A - X + C.T @ C
        scale = (nrm(A) ** 2 + 1) * nrm(X) + nrm(C) ** 2
    R = 0.5 * (R + R.T)
    r_min = float(np.linalg.eigvalsh(R)[0]) / max(float(np.abs(R).max()), 1e-300) \
        if R.size else 1.0
    F = np.linalg.solve(R, N.T) if R.size else np.zeros((0, A.shape[0]))
    scale += float(nrm(N) * nrm(F))
    return float(nrm(base + N @ F)) / max(scale, 1e-300), r_min, F


class BoundedRealCertificate(Certificate):
    """The Riccati solution ``"bounded_real_X"`` at ``"bounded_real_gamma"`` (γ_r), the
    level it proves (``"bounded_real_level"``) and the controller (``"bounded_real_K"``),
    beside the method's own data; :meth:`check` re-verifies the claim from ``P`` and the
    controller (module docstring)."""

    KEYS = ("bounded_real_K", "bounded_real_level", "bounded_real_gamma", "bounded_real_X",
            "bounded_real_reason")

    def method_data(self) -> dict[str, Any]:
        """The method's own data, without the bounded-real entries."""
        return {k: v for k, v in self.items() if k not in self.KEYS}

    def check(self, P, nmeas: int, ncon: int) -> CertificateCheck:
        if self.get("bounded_real_X") is None:
            return CertificateCheck(False, {}, self.get("bounded_real_reason",
                                                        "no bounded-real matrix"))
        CL = lft(P, as_statespace(self["bounded_real_K"]), nmeas, ncon)
        A, B, C, D = ss_matrices(CL)
        X, g_r = np.asarray(self["bounded_real_X"]), float(self["bounded_real_gamma"])
        if X.shape != A.shape:
            return CertificateCheck(False, {}, "X does not fit the closed loop of P and K")
        continuous = is_continuous(CL)
        res, r_min, F = _terms(A, B, C, D, X, g_r, continuous)
        ev = np.linalg.eigvalsh(X) if X.size else np.ones(1)
        figures = {"level": float(self["bounded_real_level"]), "gamma_riccati": g_r,
                   "residual": res,
                   "R_min_eig": r_min,
                   "min_eig_X": float(ev[0]) / max(float(np.abs(ev).max()), 1e-300),
                   "stable": float(is_stable(CL)),
                   "riccati_loop_stable": float(is_stable(statespace(A + B @ F, B, C, D,
                                                                     CL.dt)))}
        ok = (g_r < figures["level"] and r_min > 0 and res <= RESIDUAL_TOL
              and figures["min_eig_X"] >= -RESIDUAL_TOL and figures["stable"] == 1.0
              and figures["riccati_loop_stable"] == 1.0)
        return CertificateCheck(bool(ok), figures)


def bounded_real_certificate(K, closed_loop, gamma: float, norm: float,
                             data: Mapping[str, Any] | None = None) -> BoundedRealCertificate:
    """The certificate that ``‖closed_loop‖∞ < gamma`` for a loop of exact norm ``norm``,
    with the method's ``data`` kept beside it. When no ``X`` can be computed (unstable
    loop, ``gamma ≤ norm``, a solver failure) the certificate says why and its check
    fails."""
    out = dict(data or {})
    g_r = 0.5 * (norm + gamma)
    out.update(bounded_real_K=K, bounded_real_level=float(gamma),
               bounded_real_gamma=float(g_r), bounded_real_X=None)
    if not (math.isfinite(norm) and gamma > norm):
        out["bounded_real_reason"] = (f"no level to certify: exact norm {norm:.6g}, "
                                      f"level {gamma:.6g}")
        return BoundedRealCertificate(out)
    A, B, C, D = ss_matrices(closed_loop)
    continuous = is_continuous(closed_loop)
    solve = sla.solve_continuous_are if continuous else sla.solve_discrete_are
    try:
        X = solve(A, B, C.T @ C, D.T @ D - g_r**2 * np.eye(B.shape[1]), s=C.T @ D,
                  balanced=True)
    except (np.linalg.LinAlgError, ValueError) as err:
        X = _deflated_solution(A, B, C, D, g_r) if continuous else None
        if X is None:
            out["bounded_real_reason"] = f"the bounded-real Riccati equation failed: {err}"
    if X is not None:
        out["bounded_real_X"] = 0.5 * (X + X.T)
    return BoundedRealCertificate(out)


def _deflated_solution(A, B, C, D, g_r: float) -> np.ndarray | None:
    """The continuous bounded-real equation by :func:`lmi_gimc.synthesis.care.solve_care`
    (deflation and symplectic scaling: stiff loops whose Hamiltonian scipy's ordered Schur
    form cannot split), written ``ÃᵀX + XÃ + X B R⁻¹ Bᵀ X + Cᵀ(I + D R⁻¹ Dᵀ)C = 0`` with
    ``Ã = A + B R⁻¹ DᵀC``; None when it has no stabilising solution either, or ``γ_r`` is
    not finite."""
    if not math.isfinite(g_r):
        return None
    R = g_r**2 * np.eye(B.shape[1]) - D.T @ D
    try:
        Ri = np.linalg.inv(R)
        Q = C.T @ (np.eye(C.shape[0]) + D @ Ri @ D.T) @ C
        sol = solve_care(A + B @ Ri @ D.T @ C, B @ Ri @ B.T, 0.5 * (Q + Q.T),
                         q_scale=float(np.linalg.norm(C, 2)) ** 2)
    except (np.linalg.LinAlgError, ValueError):
        return None
    return sol.X
