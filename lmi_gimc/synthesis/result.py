"""One result type for every synthesis method, verified independently of the method."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from ..bases import fastest_pole
from ..norms import hinf_norm
from ..systems import (
    as_statespace,
    lft,
    poles,
    stability_margin,
)
from .certificates import Certificate, bounded_real_certificate

__all__ = ["Design", "SolveStats", "verify_controller"]


@dataclass(frozen=True)
class SolveStats:
    """What every method reports about its own computation (seconds; None: not known).

    ``compile_time`` builds the problem data (transforms, LMI data, bases), ``solve_time``
    is spent in the method's solvers, ``verify_time`` in :func:`verify_controller`;
    ``iterations`` counts the method's outer steps (γ tests, SDP passes, grid rounds).
    """

    solver: str | None = None
    status: str | None = None
    iterations: int | None = None
    compile_time: float | None = None
    solve_time: float | None = None
    verify_time: float | None = None

    @classmethod
    def from_info(cls, info: Mapping[str, Any]) -> SolveStats:
        def num(key):
            v = info.get(key)
            return None if v is None else float(v)
        it = info.get("iterations")
        return cls(solver=None if info.get("solver") is None else str(info["solver"]),
                   status=None if info.get("status") is None else str(info["status"]),
                   iterations=None if it is None else int(it),
                   compile_time=num("compile_time"), solve_time=num("solve_time"),
                   verify_time=num("verify_time"))


@dataclass
class Design:
    """An H∞ design: the controller, what the method claims, and what was verified.

    Attributes
    ----------
    method : str
        ``"lmi"``, ``"riccati"`` or ``"youla"``.
    plant : control.StateSpace
        The generalized plant ``P`` (inputs ``[w; u]``, outputs ``[z; y]``).
    nmeas, ncon : int
        Number of measurements ``y`` and controls ``u``.
    controller : control.StateSpace
        ``K`` with python-control's convention ``u = K y`` (positive feedback), closed loop
        ``lft(P, K)``.
    gamma_opt : float
        The method's estimate of the optimal (infimal) γ over all stabilising controllers
        (for the Youla method: over its basis, on its grid after refinement).
    gamma_opt_accuracy : float or None
        Stated absolute accuracy of ``gamma_opt`` (how it was established is in ``info``).
    gamma_target : float
        The level the delivered controller was designed for, ``(1 + backoff)·gamma_opt``
        or the user's explicit ``gamma``.
    closed_loop : control.StateSpace
        ``lft(P, K)``, computed by :func:`lmi_gimc.systems.lft`.
    gamma : float
        The **exact H∞ norm** of ``closed_loop`` by :func:`lmi_gimc.hinf_norm` (``inf`` if
        unstable): the number to rely on.
    peak_frequency : float
        Frequency (rad/s) of that peak.
    stable : bool
        Closed-loop internal stability (all eigenvalues of the closed-loop realisation).
    info : dict
        Method-specific figures: solver, status, iterations, timings (``compile_time``,
        ``solve_time``, ``verify_time`` in seconds), conditioning, notes.
    certificate : Certificate
        The method's certificate data (e.g. LMI matrices R or sigma; Riccati X, Y) with
        ``.check(P, nmeas, ncon)``: the Riccati method's re-evaluates its theorem; every
        other method's is a :class:`~lmi_gimc.synthesis.certificates.BoundedRealCertificate`
        of the delivered loop at ``max(gamma_target, gamma·(1 + 1e-6))``.
    objective : {"hinf", "h2"}
        What the method minimised. For ``"h2"`` (:func:`lmi_gimc.h2syn`) ``gamma_opt`` is
        NaN and ``gamma_target`` inf (no H∞ claim); ``gamma`` is still the exact H∞ norm.
    h2_norm : float or None
        Exact H2 norm of ``closed_loop`` by Gramians (``inf`` if unstable, or continuous
        with a nonzero feedthrough); set by H2 designs.
    h2_opt : float or None
        The H2 method's own value of the optimum (e.g. from its Riccati solutions).
    stats : SolveStats
        Solver, status, iterations and timings, typed (also in ``info``).
    warnings : list of str
        The warnings the method emitted while designing (also emitted as warnings).
    """

    method: str
    plant: ct.StateSpace
    nmeas: int
    ncon: int
    controller: ct.StateSpace
    gamma_opt: float
    gamma_opt_accuracy: float | None
    gamma_target: float
    closed_loop: ct.StateSpace
    gamma: float
    peak_frequency: float
    stable: bool
    info: dict[str, Any] = field(default_factory=dict)
    certificate: Certificate = field(default_factory=Certificate)
    objective: str = "hinf"
    h2_norm: float | None = None
    h2_opt: float | None = None
    stats: SolveStats = field(default_factory=SolveStats)
    warnings: list[str] = field(default_factory=list)

    @classmethod
    def from_controller(
        cls,
        method: str,
        P,
        nmeas: int,
        ncon: int,
        K,
        *,
        gamma_opt: float,
        gamma_opt_accuracy: float | None,
        gamma_target: float,
        info: dict[str, Any] | None = None,
        certificate: Certificate | Mapping[str, Any] | None = None,
        verification: dict[str, Any] | None = None,
    ) -> Design:
        """Verify ``K`` on ``P`` (:func:`verify_controller`) and wrap it as a Design.

        Every synthesis method ends here, so no method can report a γ it did not verify.
        ``verification``: the result of :func:`verify_controller` for this very ``K`` and
        ``P`` (methods that verified the controller while choosing it pass it to avoid
        computing the same norm twice); it is used only if it was made for these objects.
        """
        v = verification
        if not (v is not None and v.get("controller") is K and v.get("plant") is P
                and v.get("nmeas") == nmeas and v.get("ncon") == ncon):
            v = verify_controller(P, K, nmeas, ncon)
        info = dict(info or {})
        if not isinstance(certificate, Certificate):
            level = max(float(gamma_target), v["gamma"] * (1.0 + 1e-6))
            certificate = bounded_real_certificate(K, v["closed_loop"], level, v["gamma"],
                                                   dict(certificate or {}))
        info["verify_time"] = v["verify_time"]
        info["stability_margin"] = v["stability_margin"]
        info["closed_loop_condition"] = v["condition"]
        return cls(
            method=method,
            plant=as_statespace(P),
            nmeas=int(nmeas),
            ncon=int(ncon),
            controller=as_statespace(K),
            gamma_opt=float(gamma_opt),
            gamma_opt_accuracy=None if gamma_opt_accuracy is None else float(gamma_opt_accuracy),
            gamma_target=float(gamma_target),
            closed_loop=v["closed_loop"],
            gamma=v["gamma"],
            peak_frequency=v["peak_frequency"],
            stable=v["stable"],
            info=info,
            certificate=certificate,
            stats=SolveStats.from_info(info),
        )

    # -- derived figures -------------------------------------------------------------------
    @property
    def order(self) -> int:
        """Number of states of the controller realisation."""
        return int(self.controller.nstates)

    @property
    def controller_poles(self) -> np.ndarray:
        return poles(self.controller)

    @property
    def fastest_controller_pole(self) -> float:
        """Largest pole magnitude of the controller (rad/s; 0 for a static controller).

        For a discrete controller, the magnitude of the corresponding continuous pole
        ``|log(z)|/dt``.
        """
        return fastest_pole(self.controller)

    @property
    def verified(self) -> bool:
        """Closed loop stable and its exact norm no worse than the target (within 1e-6).

        For an H2 design: stable and the exact H2 norm within 1e-6 of the method's value
        (of the closed loop without its feedthrough when ``info["d11_nonzero"]``).
        """
        if self.objective == "h2":
            achieved = (self.info.get("h2_norm_strictly_proper") if self.info.get("d11_nonzero")
                        else self.h2_norm)
            return bool(self.stable and achieved is not None and self.h2_opt is not None
                        and achieved <= self.h2_opt * (1 + 1e-6) + 1e-12)
        return bool(self.stable and self.gamma <= self.gamma_target * (1 + 1e-6))

    def to_dict(self, *, matrices: bool = True) -> dict[str, Any]:
        """Standard-JSON data: :meth:`summary`, the typed stats, the warnings and (with
        ``matrices``) the controller as ``{"A", "B", "C", "D", "dt"}``."""
        from ..serialize import statespace_dict, to_jsonable

        out = to_jsonable(self.summary())
        out["stats"] = to_jsonable(self.stats)
        out["warnings"] = list(self.warnings)
        if matrices:
            out["controller"] = statespace_dict(self.controller)
        return out

    def summary(self) -> dict[str, Any]:
        """Plain-data summary (JSON-serialisable) of the figures a user compares."""
        def num(x):
            return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)
        return {
            "method": self.method,
            "gamma_opt": num(self.gamma_opt),
            "gamma_opt_accuracy": num(self.gamma_opt_accuracy),
            "gamma_target": num(self.gamma_target),
            "gamma_exact": num(self.gamma),
            "peak_frequency": num(self.peak_frequency),
            "stable": bool(self.stable),
            "verified": self.verified,
            "controller_order": self.order,
            "fastest_controller_pole": num(self.fastest_controller_pole),
            "status": self.info.get("status"),
            "compile_time": num(self.info.get("compile_time")),
            "solve_time": num(self.info.get("solve_time")),
            "verify_time": num(self.info.get("verify_time")),
            **({"objective": "h2", "h2_norm": num(self.h2_norm), "h2_opt": num(self.h2_opt)}
               if self.objective == "h2" else {}),
        }


def verify_controller(P, K, nmeas: int, ncon: int, *, tol: float = 1e-10) -> dict[str, Any]:
    """Independent check of a controller: closed loop, stability and exact H∞ norm.

    Uses only :func:`lmi_gimc.systems.lft`, the eigenvalues of the closed-loop realisation
    and :func:`lmi_gimc.hinf_norm` — nothing from the method that designed ``K``.

    Stability and the norm are both decided on the full closed-loop realisation (internal
    stability: hidden modes count). Note: exactly uncontrollable modes (e.g. a
    never-excited estimator error) with fast controller poles can make that ``A`` very
    ill-conditioned (cond ~1e12 seen), which limits the accuracy of any frequency response
    evaluated on it to ~1e-5 relative; ``info["closed_loop_condition"]`` reports it.

    Returns a dict with ``closed_loop``, ``stable``, ``stability_margin``, ``gamma``,
    ``peak_frequency``, ``condition`` and ``verify_time`` (and the objects checked:
    ``controller``, ``plant``, ``nmeas``, ``ncon``).
    """
    t0 = time.perf_counter()
    K_given, P_given = K, P
    K = as_statespace(K, name="K")
    CL = lft(P, K, nmeas, ncon)
    margin = stability_margin(CL)
    stable = margin > 0
    if stable:
        gamma, w = hinf_norm(CL, tol=tol, return_frequency=True)
    else:
        gamma, w = math.inf, math.nan
    return {
        "controller": K_given,
        "plant": P_given,
        "nmeas": nmeas,
        "ncon": ncon,
        "closed_loop": CL,
        "stable": bool(stable),
        "stability_margin": float(margin),
        "gamma": float(gamma),
        "peak_frequency": float(w),
        "condition": float(np.linalg.cond(np.asarray(CL.A))) if CL.nstates else 1.0,
        "verify_time": time.perf_counter() - t0,
    }
