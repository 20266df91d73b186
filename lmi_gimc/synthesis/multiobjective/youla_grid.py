"""The gridded Youla route of :func:`lmi_gimc.multiobjective`: every channel a constraint
of the frequency-gridded SOCP.

The objective channel is minimised by :func:`lmi_gimc.synthesis.youla.hinfsyn_youla` on
the subplant of its ``w`` and ``z``; each constraint channel enters as a
:class:`~lmi_gimc.synthesis.youla.HinfBound` on its own subplant (the same ``u`` and
``y``, so its closed loop is affine in the same Q). The program is exact over the basis
up to the grid, and the grid is refined until every channel's exact norm meets its level:
the objective's to ``tol`` of the grid bound, each constraint's to ``rtol`` of its bound.
The grid bound is a lower bound over the basis only (not over all controllers).
"""

from __future__ import annotations

import inspect
import time
from typing import Any

from ...errors import OptionError, VerificationError
from ...systems import is_stable, lft, stability_margin
from ..result import Design, verify_controller
from ..youla import HinfBound, hinfsyn_youla, minimal_realization
from .result import ChannelResult, MultiobjectiveDesign
from .specs import H2, subplant
from .verification import NORM_RTOL, check_channel, check_region
from .youla_route import check_basis, towards_zero

__all__ = ["solve_grid", "NOTE"]

#: keywords of hinfsyn_youla that the route sets itself
_SET_HERE = {"P", "nmeas", "ncon", "basis", "specs"}

NOTE = ("Q over the basis with every channel a constraint of the gridded SOCP, the grid "
        "refined until each channel's exact norm meets its level: exact over the basis; "
        "the grid bound is a lower bound over this basis only")


def _check(st, basis) -> None:
    if any(isinstance(s, H2) for s in st.specs):
        raise OptionError("youla_program='grid' takes H∞ channels only (use "
                          "youla_program='kyp' or method='lmi' for H2)")
    check_basis(basis, st.region, st.P.dt or 0)


def _youla_options(options: dict[str, Any]) -> dict[str, Any]:
    """``youla_options`` checked against :func:`hinfsyn_youla`'s keywords."""
    taken = set(inspect.signature(hinfsyn_youla).parameters) - _SET_HERE
    unknown = sorted(set(options) - taken)
    if unknown:
        raise OptionError(f"youla_options: {unknown[0]!r} is not an option of the gridded "
                          f"route (it takes {sorted(taken)})")
    return dict(options)


def _design(st, basis, youla_options: dict[str, Any]) -> Design:
    """The objective's Youla design with the constraints as HinfBound specifications."""
    chans = st.user_chans
    Pobj = subplant(st.P, st.nmeas, st.ncon, chans[0])
    bounds = [HinfBound(subplant(st.P, st.nmeas, st.ncon, ch), float(s.bound),
                        rtol=NORM_RTOL, name=s.label)
              for ch, s in zip(chans[1:], st.specs[1:], strict=True)]
    opts = {"central": "zero" if is_stable(st.P) else "h2", **_youla_options(youla_options)}
    return hinfsyn_youla(Pobj, st.nmeas, st.ncon, basis=basis, specs=bounds, **opts)


def solve_grid(st, basis, t_start: float,
               youla_options: dict[str, Any] | None = None) -> MultiobjectiveDesign:
    """The gridded Youla route on the setup ``st`` of :func:`lmi_gimc.multiobjective`."""
    _check(st, basis)
    d = _design(st, basis, dict(youla_options or {}))
    out = _verified(st, d, basis, _minimal(d.controller), t_start)
    if not out.verified:
        out = _verified(st, d, basis, d.controller, t_start)
    if not out.verified:
        bad = [f"{c.spec.label}: exact {c.norm:.6g} > level {c.bound:.6g}"
               for c in out.channels if not c.satisfied]
        raise VerificationError("youla_program='grid': the design does not verify: "
                                + ("closed loop unstable; " if not out.stable else "")
                                + "; ".join(bad), status="not_verified",
                                details={"optimum": out.optimum},
                                hint="a larger basis, or looser constraints")
    return towards_zero(out, lambda alpha: _verified(
        st, d, basis, _minimal(_scaled(d, alpha)), t_start, moved=True),
        d.certificate["theta"])


def _scaled(d: Design, alpha: float):
    """The controller of the design's coefficients scaled by ``alpha`` (Q ← αQ around the
    central controller of its parametrisation)."""
    c = d.certificate
    return c["parametrization"].controller(c["basis"].realize(alpha * c["theta"]))


def _minimal(K):
    """``K`` without the modes the central controller's generator leaves uncontrollable
    or unobservable (the plant's, for ``central="zero"``), when ``K`` is stable."""
    return minimal_realization(K, 1e-12) if K.nstates and is_stable(K) else K


#: entries of the Youla design's info that describe its own Q, not a moved one
_Q_KEYS = ("dense_grid_max", "theta_norm", "q_order", "polished", "bounds")


def _verified(st, d: Design, basis, K, t_start: float,
              moved: bool = False) -> MultiobjectiveDesign:
    """Every channel of ``lft(P, K)`` checked exactly against its level; ``moved``: K is
    not the design's own controller (its Q-specific info is left out)."""
    CL = lft(st.P, K, st.nmeas, st.ncon)
    stable = bool(stability_margin(CL) > 0)
    beta = float(d.gamma_opt)
    Pobj = subplant(st.P, st.nmeas, st.ncon, st.user_chans[0])
    v = verify_controller(Pobj, K, st.nmeas, st.ncon)
    target = max(float(d.gamma_target), float(v["gamma"])) if stable \
        else float(d.gamma_target)
    obj = ChannelResult(st.specs[0], "objective", target, float(v["gamma"]),
                        float(v["peak_frequency"]),
                        bool(v["stable"] and v["gamma"] <= target * (1 + NORM_RTOL)))
    cons = tuple(check_channel(CL, ch, "constraint", s.bound)
                 for ch, s in zip(st.user_chans[1:], st.specs[1:], strict=True))
    reg = None if st.region is None else check_region(st.region, CL)
    info = {"method": "youla-grid", "basis": repr(basis), "n_functions": basis.n_functions,
            "conservative": False, "note": NOTE, "converged": d.info.get("converged"),
            "iterations": d.info.get("iterations"), "grid_size": d.info.get("grid_size"),
            "bounds": {c.spec.label: {"bound": c.bound, "norm": c.norm, "met": c.satisfied}
                       for c in cons}, "central": d.info.get("central"),
            "solve_time": d.info.get("solve_time"),
            "total_time": time.perf_counter() - t_start}
    design = Design.from_controller(
        "multiobjective-youla-grid", Pobj, st.nmeas, st.ncon, K, gamma_opt=beta,
        gamma_opt_accuracy=max(float(v["gamma"]) - beta, 0.0), gamma_target=target,
        info={**{k: v_ for k, v_ in d.info.items() if not (moved and k in _Q_KEYS)},
              **info}, verification=v)
    return MultiobjectiveDesign("youla-grid", st.P, st.nmeas, st.ncon, K, CL, stable, beta,
                                max(float(v["gamma"]) - beta, 0.0), target, obj, cons, reg,
                                design, info)
