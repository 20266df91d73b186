"""Multiobjective synthesis entry point: specifications -> verified design."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ...errors import (
    AssumptionError,
    InfeasibleError,
    OptionError,
    SolverError,
    VerificationError,
)
from ...systems import (
    PlantBlocks,
    balance_io,
    balance_states,
    lft,
    partition,
    stability_margin,
    statespace,
)
from ..conic import sdp_solvers
from ..result import Design, verify_controller
from . import passes, program, youla_grid, youla_route
from .recovery import (
    ControllerMatrices,
    feedforward_controller,
    is_feedforward,
    project_feedthrough,
    recover_controller,
    with_d22,
)
from .regions import Region, region_lmis, region_violation
from .result import ChannelResult, MultiobjectiveDesign
from .specs import H2, ChannelBlocks, Hinf, channel_blocks, fixed_gain, subplant
from .verification import NORM_RTOL, check_channel, check_region

__all__ = ["multiobjective", "METHODS"]

METHODS = ("lmi", "youla")
#: times the Youla route re-solves with the constraints its exact norms missed tightened
YOULA_RETIGHTEN = 3

#: Clarabel options used unless the caller overrides them: the iterate of an
#: "InsufficientProgress" stop is returned (as optimal_inaccurate); every controller is
#: verified independently, and the passes keep only the lowest optimum.
_DEFAULT_OPTIONS = {"max_iter": 400, "accept_unknown": True, "chordal_decomposition_enable": False}

_NOTE = ("one common Lyapunov matrix for every specification (Scherer-Gahinet-Chilali): "
         "the optimum is an upper bound on the true multiobjective optimum (conservative); "
         "exact for a single specification without a pole region")


def _specs(minimize, constraints) -> list:
    if not isinstance(minimize, Hinf | H2):
        raise OptionError(f"minimize: expected lmi_gimc.Hinf(...) or lmi_gimc.H2(...), got "
                          f"{type(minimize).__name__}")
    if minimize.bound is not None:
        raise OptionError(f"minimize: the objective {minimize.label} takes no bound (give "
                          "the bound to a constraint instead)")
    if isinstance(constraints, Hinf | H2):
        constraints = [constraints]
    out = [minimize]
    for k, spec in enumerate(constraints or ()):
        if not isinstance(spec, Hinf | H2):
            raise OptionError(f"constraints[{k}]: expected Hinf(...) or H2(...), got "
                              f"{type(spec).__name__}")
        if spec.bound is None:
            raise OptionError(f"constraints[{k}]: {spec.label} needs a bound")
        out.append(spec)
    return out


def _options(method, backoff, solver, region) -> str:
    if method not in METHODS:
        raise OptionError(f"method: {method!r} is not available; choose one of {list(METHODS)}")
    if not (isinstance(backoff, int | float) and math.isfinite(backoff) and 0 < backoff < 1):
        raise OptionError(f"backoff must be in (0, 1), got {backoff!r}")
    if region is not None and not isinstance(region, Region):
        raise OptionError(f"region: expected lmi_gimc.Region(...) or None, got "
                          f"{type(region).__name__}")
    name = str(solver).upper()
    available = sdp_solvers()
    if name not in available:
        raise OptionError(f"solver: {solver!r} is not an installed cvxpy SDP solver; "
                          f"installed: {available}")
    return name


def _scaled(b: PlantBlocks, scale: bool):
    """Balanced blocks with ``D22 = 0``, the scaled ``D22`` and the i/o scalings."""
    su, sy = np.ones(b.nu), np.ones(b.ny)
    if scale:
        b, _ = balance_states(b)
        b, su, sy = balance_io(b)
    return replace(b, D22=np.zeros_like(b.D22)), b.D22, su, sy


def _form(b: PlantBlocks, region: Region | None, formulation: str) -> str:
    """``"feedforward"`` when ``D21`` is invertible and ``A − B1 D21⁻¹ C2`` has its
    eigenvalues strictly inside the stability region and the pole region, else ``"full"``."""
    if formulation not in ("auto", "full", "feedforward"):
        raise OptionError(f"formulation must be 'auto', 'full' or 'feedforward', got "
                          f"{formulation!r}")
    if formulation == "full":
        return "full"
    ev = is_feedforward(b)
    ok = ev is not None
    if ok:
        scale = np.maximum(np.abs(ev), 1e-300)
        stab = ev.real if not b.dt else np.abs(ev) - 1
        ok = bool(np.all(stab < -1e-6 * (1 if b.dt else scale)))
        if ok and region is not None:
            ok = bool(np.all(region_violation(region, ev, b.dt) < -1e-6 * scale))
    if formulation == "feedforward" and not ok:
        raise OptionError("formulation='feedforward' needs D21 square invertible and the "
                          "eigenvalues of A - B1 D21^-1 C2 strictly inside the stability "
                          "region and the pole region")
    return "feedforward" if ok else "full"


def _controller(form: str, bs: PlantBlocks, D22s, su, sy, chans: list[ChannelBlocks],
                values: dict):
    """Recover K (user's units) from the stage-2 variables of the scaled plant."""
    if not bs.dt:
        pairs = [(ch.D12, ch.D21) for ch in chans if isinstance(ch.spec, H2)]
        values = {**values, "Dh": project_feedthrough(values["Dh"], pairs)}
    recover = recover_controller if form == "full" else feedforward_controller
    Km = with_d22(recover(bs, values), D22s)
    K = statespace(Km.AK, Km.BK * sy[None, :], su[:, None] * Km.CK,
                   su[:, None] * Km.DK * sy[None, :], bs.dt)
    return K, Km


def _levels(specs, first=None) -> list:
    """SDP levels: γ for H∞, ν² for H2 (``first`` replaces the objective's)."""
    out = [s.bound if isinstance(s, Hinf) else s.bound**2 for s in specs[1:]]
    if first is not None:
        out.insert(0, first if isinstance(specs[0], Hinf) else first**2)
    return out


#: stated relative accuracy of an optimum that no second pass confirms
UNCONFIRMED_RTOL = 0.05
#: least stated relative accuracy of a confirmed optimum: passes that agree to their
#: stopping rule still sit up to a few 1e-7 from the infimum (docs/multiobjective.md)
CONFIRMED_RTOL_FLOOR = 1e-6


def _accuracy(ps: passes.PassesResult, optimum: float, is_h2: bool, pass_rtol: float) -> float:
    """Twice the spread of the two lowest pass optima (objective units;
    :data:`UNCONFIRMED_RTOL` relative with one pass), at least ``max(pass_rtol,
    CONFIRMED_RTOL_FLOOR)·optimum``, and at least the distance down to the certified lower
    bound of the duals (:mod:`.bound`) when there is one. The spread is the agreement of
    the passes, not a bound: it covers a level that lies below the optimum (an
    inaccurate primal point); the dual bound covers one that plateaus above it
    (docs/multiobjective.md)."""
    floor = max(pass_rtol, CONFIRMED_RTOL_FLOOR) * optimum
    lv = sorted(ps.levels)
    if len(lv) < 2:
        spread = UNCONFIRMED_RTOL * optimum
    else:
        spread = 2 * (lv[1] - lv[0])
        if is_h2:
            spread = spread / (2 * max(optimum, 1e-300))
    if ps.lower is None:
        return float(max(spread, floor))
    low = math.sqrt(max(ps.lower, 0.0)) if is_h2 else ps.lower
    return float(max(optimum - low, min(spread, UNCONFIRMED_RTOL * optimum), floor))


@dataclass(frozen=True)
class _Setup:
    """Everything fixed before the SDPs: the user's problem and its scaled blocks."""

    P: Any
    nmeas: int
    ncon: int
    specs: list
    user_chans: list[ChannelBlocks]
    region: Region | None
    parts: list
    solver: str
    options: dict[str, Any]
    form: str
    bs: PlantBlocks
    D22s: np.ndarray
    su: np.ndarray
    sy: np.ndarray


def _setup(P, nmeas, ncon, minimize, constraints, region, method, backoff, solver,
           solver_options, scale, formulation) -> _Setup:
    specs = _specs(minimize, constraints)
    name = _options(method, backoff, solver, region)
    opts = {**(_DEFAULT_OPTIONS if name == "CLARABEL" else {}), **(solver_options or {})}
    b = partition(P, nmeas, ncon)
    wheres = ["minimize"] + [f"constraints[{k}]" for k in range(len(specs) - 1)]
    user_chans = [channel_blocks(s, b, where=w) for s, w in zip(specs, wheres, strict=True)]
    parts = [] if region is None else region_lmis(region, b.dt)
    bs, D22s, su, sy = _scaled(b, scale)
    form = _form(bs, region, formulation)
    st = _Setup(P, int(nmeas), int(ncon), specs, user_chans, region, parts, name, opts,
                form, bs, D22s, su, sy)
    check_fixed_gains(b, st, method)
    return st


def _objective(st: _Setup, K, CL, target: float):
    """The objective's ChannelResult and, for H∞, its Design (one exact norm for both)."""
    ch = st.user_chans[0]
    if isinstance(ch.spec, H2):
        return check_channel(CL, ch, "objective", target), None, None
    Pc = subplant(st.P, st.nmeas, st.ncon, ch)
    v = verify_controller(Pc, K, st.nmeas, st.ncon)
    ok = bool(v["stable"] and v["gamma"] <= target * (1 + NORM_RTOL))
    return ChannelResult(ch.spec, "objective", float(target), v["gamma"],
                         v["peak_frequency"], ok), Pc, v


def _deliver(st: _Setup, ps: passes.PassesResult, optimum: float, accuracy: float,
             attempt: tuple[int, str, float], strictness: float, kappa_max: float,
             t_start: float) -> MultiobjectiveDesign:
    """Stage 2 at ``(1 + backoff)·optimum``, the controller, and its verification.

    ``attempt = (coordinates, conditioning, backoff)``: the index into
    ``ps.coordinates`` and the controller-stage options.
    """
    which, conditioning, backoff = attempt
    bs, lyapunov = ps.coordinates[which]
    chans = [channel_blocks(s, bs) for s in st.specs]
    target = (1 + backoff) * optimum
    margin = strictness * max(1.0, ps.stage.level)
    tau = 10.0 * max([1.0] + [float(np.max(np.linalg.eigvalsh(v))) for v in lyapunov.values()])
    s2 = program.solve_controller(st.form, bs, chans, _levels(st.specs, target), st.parts,
                                  st.solver, st.options, margin=margin, kappa_max=kappa_max,
                                  tau=tau, objective=conditioning)
    K, Km = _controller(st.form, bs, st.D22s, st.su, st.sy, chans, s2.values)
    t0 = time.perf_counter()
    CL = lft(st.P, K, st.nmeas, st.ncon)
    stable = bool(stability_margin(CL) > 0)
    obj, Pc, v = _objective(st, K, CL, target)
    cons = tuple(check_channel(CL, ch, "constraint", s.bound)
                 for ch, s in zip(st.user_chans[1:], st.specs[1:], strict=True))
    reg = None if st.region is None else check_region(st.region, CL)
    info = _info(ps, s2, Km, time.perf_counter() - t0, t_start, st)
    info.update(backoff=backoff, conditioning=conditioning, coordinates=which)
    design = None if Pc is None else Design.from_controller(
        "multiobjective-lmi", Pc, st.nmeas, st.ncon, K, gamma_opt=optimum,
        gamma_opt_accuracy=accuracy, gamma_target=target, info=dict(info), verification=v)
    return MultiobjectiveDesign("lmi", st.P, st.nmeas, st.ncon, K, CL, stable, optimum,
                                accuracy, target, obj, cons, reg, design, info)


def multiobjective(P, nmeas: int, ncon: int, *, minimize, constraints=(), region=None,
                   method: str = "lmi", backoff: float = 0.01, solver: str = "CLARABEL",
                   solver_options: dict[str, Any] | None = None, scale: bool = True,
                   strictness: float = 1e-8, kappa_max: float = 10.0,
                   formulation: str = "auto", conditioning: str = "kappa",
                   max_passes: int = 6, pass_rtol: float = 1e-7,
                   basis=None, youla_program: str = "kyp",
                   youla_options: dict[str, Any] | None = None) -> MultiobjectiveDesign:
    """Minimise one channel's H∞ or H2 norm subject to H∞/H2 bounds and a pole region.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``, continuous or discrete.
    nmeas, ncon : int
        Number of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    minimize : Hinf or H2
        The objective channel, without a bound.
    constraints : sequence of Hinf / H2, optional
        Channels with bounds: ``‖T_zw‖∞ ≤ bound`` or ``‖T_zw‖₂ ≤ bound``.
    region : Region, optional
        Every closed-loop pole (plant and controller states) inside it.
    method : {"lmi", "youla"}
        ``"lmi"``: Scherer–Gahinet–Chilali LMIs, one common Lyapunov matrix (conservative).
        ``"youla"``: Q over ``basis``, exact over it, constraints to 1e-9 (:mod:`.youla_route`).
    backoff : float, default 0.01
        The controller is designed at ``(1 + backoff)·optimum``. If it cannot be built or
        does not verify, other coordinates, the other ``conditioning``, then
        ``4·backoff`` and ``20·backoff`` (at most 0.5) are tried (``info["backoff"]``,
        ``info["controller_attempts"]``).
    solver, solver_options
        An installed cvxpy SDP solver (default Clarabel) and its options.
    scale : bool, default True
        Balance states and the u/y scalings before building the LMIs (undone in K).
    strictness, kappa_max, max_passes, pass_rtol
        SGC numerics: the controller-stage LMI margin (relative to ``max(1, optimum)``),
        the cap on its conditioning variable, the rescaling passes of the optimum
        (:mod:`.passes`) and their relative stopping rule.
    formulation : {"auto", "full", "feedforward"}
        ``"auto"``: the reduced disturbance-feedforward LMIs when they apply (:mod:`.sgc`),
        else — or when they give no verified controller (``info["feedforward_failure"]``)
        — the full SGC variables.
    conditioning : {"kappa", "none"}
        Controller stage: maximise ``κ`` with ``eig(XY) ≥ κ²`` (full) or ``Y ⪰ κI``
        (feedforward), or solve for a feasible point only.
    basis : lmi_gimc.bases.Basis
        The controller's basis for ``method="youla"`` (its poles are the controller's).
    youla_program, youla_options
        ``method="youla"``: ``"kyp"`` (:mod:`.youla_route`, one bounded-real LMI per
        channel; H∞ and H2 channels, a stable P with ``P22 = 0``, ``nu = ny = 1``) or ``"grid"``
        (:mod:`.youla_grid`, the gridded SOCP; H∞ channels, any stabilisable P), and for
        ``"grid"`` options of :func:`~lmi_gimc.synthesis.youla.hinfsyn_youla`.

    Returns
    -------
    MultiobjectiveDesign
        Controller ``K`` (``u = K y``, full order), closed loop ``lft(P, K)`` and, for
        every channel, the exact norm beside its level; the region check; ``design``.

    Raises
    ------
    OptionError
        A bad argument (named).
    InfeasibleError
        No controller meets the constraints with a common Lyapunov matrix (the exact
        problem may still be feasible), or a bound is below a gain that no controller
        changes (:func:`check_fixed_gains`).
    AssumptionError
        ``method="lmi"``: a bound equals such a gain (strict LMIs cannot meet it).
    SolverError, VerificationError
        The solver failed, or no controller built verifies.
    """
    t_start = time.perf_counter()
    st = _setup(P, nmeas, ncon, minimize, constraints, region, method, backoff, solver,
                solver_options, scale, formulation)
    if method == "youla":
        return _youla_route(st, basis, youla_program, youla_options, t_start)
    return _sgc_route(st, formulation, dict(
        conditioning=conditioning, backoff=backoff, strictness=strictness,
        kappa_max=kappa_max, max_passes=max_passes, pass_rtol=pass_rtol, t_start=t_start))


def _sgc_route(st: _Setup, formulation: str, options: dict) -> MultiobjectiveDesign:
    """:func:`_sgc` in the chosen formulation; an automatic feedforward choice that gives
    no verified controller is followed by the full LMIs."""
    if st.form == "full" or formulation == "feedforward":
        return _sgc(st, **options)
    try:
        return _sgc(st, **options)
    except InfeasibleError:
        raise  # the feedforward LMIs are necessary: the full ones are infeasible too
    except SolverError as err:
        out = _sgc(replace(st, form="full"), **options)
        out.info["feedforward_failure"] = str(err)
        return out


def check_fixed_gains(b: PlantBlocks, st: _Setup, method: str) -> None:
    """Refuse an H∞ bound that the channel's controller-independent gain
    (:func:`.specs.fixed_gain`) exceeds, and, for ``method="lmi"``, one it meets only with
    equality: the strict LMIs of the SGC route then have no solution.

    ``b``: the blocks of ``st.P`` (unscaled). The error carries ``constraint`` (the index
    into ``constraints``), ``gain`` and ``point``.
    """
    for k, (ch, spec) in enumerate(zip(st.user_chans[1:], st.specs[1:], strict=True)):
        fg = fixed_gain(b, ch) if isinstance(spec, Hinf) else None
        if fg is None or fg.gain < spec.bound * (1 - NORM_RTOL):
            continue
        what = (f"constraints[{k}]: {spec.label} has gain {fg.gain:.9g} at {fg.point} for "
                f"every stabilising controller ({fg.vanishing} vanishes there)")
        if fg.gain > spec.bound * (1 + NORM_RTOL):
            err = InfeasibleError(f"{what}, above its bound {spec.bound:g}",
                                  status="infeasible", hint="a bound above that gain")
        elif method == "lmi":
            err = AssumptionError(
                f"{what}: its bound {spec.bound:g} can only be met with equality, which the "
                "strict LMIs of method 'lmi' exclude; method 'youla' meets it to its "
                "tolerance, or raise the bound")
        else:
            continue
        err.constraint, err.gain, err.point = k, fg.gain, fg.point
        raise err


def _sgc(st, *, conditioning, backoff, strictness, kappa_max, max_passes, pass_rtol,
         t_start) -> MultiobjectiveDesign:
    """The SGC route: the optimum by rescaling passes, then a verified controller."""
    ps = passes.optimum_passes(st.form, st.bs, st.specs, _levels(st.specs), st.parts,
                               st.solver, st.options, max_passes=max_passes,
                               pass_rtol=pass_rtol)
    is_h2 = isinstance(st.specs[0], H2)
    optimum = math.sqrt(max(ps.stage.level, 0.0)) if is_h2 else ps.stage.level
    accuracy = _accuracy(ps, optimum, is_h2, pass_rtol)
    failures = []
    for attempt in _attempts(conditioning, backoff):
        try:
            out = _deliver(st, ps, optimum, accuracy, attempt, strictness, kappa_max, t_start)
        except SolverError as err:
            failures.append(f"{attempt}: {err}")
            continue
        if out.verified:
            out.info["controller_attempts"] = failures
            return out
        failures.append(f"{attempt}: {_failure(out)}")
    raise VerificationError("no controller verified: " + " | ".join(failures),
                            status="not_verified", details={"optimum": optimum},
                            hint="a larger backoff, or looser constraints")


def _youla_route(st: _Setup, basis, program: str, options, t_start: float):
    if program not in ("kyp", "grid"):
        raise OptionError(f"youla_program must be 'kyp' or 'grid', got {program!r}")
    if program == "grid":
        return youla_grid.solve_grid(st, basis, t_start, options)
    return _youla(st, basis, t_start)


def _youla(st: _Setup, basis, t_start: float) -> MultiobjectiveDesign:
    """The Youla route (:mod:`.youla_route`): solve, realise K, verify like the SGC route.

    A constraint whose exact norm misses its bound (the LMIs hold to the solver's
    tolerance only) is tightened by its miss and the program solved again, at most
    :data:`YOULA_RETIGHTEN` times."""
    b = partition(st.P, st.nmeas, st.ncon)
    youla_route.check_plant(b, basis)
    youla_route.check_basis(basis, st.region, 0)
    levels = [s.bound for s in st.specs[1:]]
    reals = [youla_route.channel_realization(b, ch, basis) for ch in st.user_chans]
    for _ in range(YOULA_RETIGHTEN + 1):
        out, sol = _youla_once(st, b, basis, levels, reals, t_start)
        misses = [(k, c.norm / c.spec.bound) for k, c in enumerate(out.constraints)
                  if not c.satisfied and out.stable and math.isfinite(c.norm)]
        if out.verified or not misses or max(m for _, m in misses) > 1.1:
            break
        for k, ratio in misses:
            levels[k] /= ratio * (1 + 1e-6)
    if not out.verified:
        grid = not any(isinstance(s, H2) for s in st.specs)
        raise VerificationError(f"method='youla': {_failure(out)}", status="not_verified",
                                details={"optimum": sol.level},
                                hint="youla_program='grid' refines every bound to its exact "
                                     "norm (a bound no controller meets strictly, e.g. "
                                     "‖T‖∞ ≤ 1 under integral action, defeats the LMIs)"
                                if grid else None)
    return youla_route.towards_zero(out, lambda alpha: _youla_design(
        st, basis, replace(sol, theta=alpha * sol.theta), levels, t_start), sol.theta)


def _youla_once(st: _Setup, b, basis, levels: list, reals: list, t_start: float):
    """One solve of the Youla route at constraint levels ``levels`` over the channel
    realisations ``reals``: the verified :class:`MultiobjectiveDesign` (constraints judged
    against the user's bounds) and the solution."""
    sol = youla_route.solve_youla(b, st.user_chans, levels, basis, st.solver, st.options,
                                  reals)
    return _youla_design(st, basis, sol, levels, t_start), sol


def _youla_design(st: _Setup, basis, sol, levels: list, t_start: float):
    """The verified :class:`MultiobjectiveDesign` of the coefficients ``sol.theta``."""
    K = basis.realize(sol.theta)
    CL = lft(st.P, K, st.nmeas, st.ncon)
    stable = bool(stability_margin(CL) > 0)
    obj, Pc, v = _objective(st, K, CL, sol.level)
    # θ is the design: the objective is delivered at its exact norm when the solver's
    # level falls short of it (the stated accuracy covers the difference)
    target = max(sol.level, obj.norm) if stable else sol.level
    obj = replace(obj, bound=target, satisfied=stable and math.isfinite(obj.norm))
    cons = tuple(check_channel(CL, ch, "constraint", s.bound)
                 for ch, s in zip(st.user_chans[1:], st.specs[1:], strict=True))
    reg = None if st.region is None else check_region(st.region, CL)
    accuracy = max(abs(sol.level - obj.norm), 1e-6 * sol.level)
    info = {"method": "youla-kyp", "basis": repr(basis), "n_functions": basis.n_functions,
            "theta": sol.theta.tolist(), "channel_states": list(sol.states),
            "realization_error_bounds": list(sol.error_bounds), "stage1": dict(sol.stats),
            "constraint_levels": list(levels), "conservative": False,
            "note": youla_route.NOTE, "total_time": time.perf_counter() - t_start}
    design = None if Pc is None else Design.from_controller(
        "multiobjective-youla", Pc, st.nmeas, st.ncon, K, gamma_opt=sol.level,
        gamma_opt_accuracy=accuracy, gamma_target=target, info=dict(info), verification=v)
    return MultiobjectiveDesign("youla", st.P, st.nmeas, st.ncon, K, CL, stable, sol.level,
                                accuracy, target, obj, cons, reg, design, info)


def _attempts(conditioning: str, backoff: float) -> list[tuple[int, str, float]]:
    """Controller-stage attempts in order: ``(coordinates, conditioning, backoff)``; the
    next is tried only when the previous one fails or does not verify."""
    other = "none" if conditioning == "kappa" else "kappa"
    out = [(0, conditioning, backoff), (1, conditioning, backoff), (0, other, backoff)]
    for factor in (4, 20):
        out += [(0, conditioning, min(factor * backoff, 0.5)),
                (1, conditioning, min(factor * backoff, 0.5))]
    return out


def _info(ps: passes.PassesResult, s2, Km: ControllerMatrices, t_verify, t_start,
          st: _Setup) -> dict:
    solve = ps.solve_time + s2.stats["solve_time"]
    total_sdp = ps.total_time + s2.stats["total_time"]
    return {"method": "sgc", "formulation": st.form,
            "conservative": len(st.specs) > 1 or st.region is not None, "note": _NOTE,
            "passes": list(ps.levels), "dual_bound": {"lower": ps.lower, **ps.lower_log},
            "stage1": dict(ps.stage.stats),
            "stage2": dict(s2.stats), "kappa": s2.kappa, "cond_factor": Km.cond_factor,
            "solve_time": solve, "compile_time": total_sdp - solve, "verify_time": t_verify,
            "total_time": time.perf_counter() - t_start}


def _failure(out: MultiobjectiveDesign) -> str:
    bad = [f"{c.spec.label}: exact {c.norm:.9g} > level {c.bound:.9g}"
           + (f" (by {c.norm / c.bound - 1:.2g} relative; tolerance {NORM_RTOL:g})"
              if math.isfinite(c.norm) and c.bound > 0 else "")
           for c in out.channels if not c.satisfied]
    if not out.stable:
        bad.insert(0, "closed loop unstable")
    if out.region is not None and not out.region.satisfied:
        bad.append(f"pole outside {out.region.description} by {out.region.max_violation:.3g}")
    return "the recovered controller does not verify: " + "; ".join(bad)
