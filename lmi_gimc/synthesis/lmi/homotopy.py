"""Stage 4 of the LMI method: the γ-homotopy from a generous level down to the target
``γ_b``, and the choice of the level delivered (:func:`reach_target`,
:func:`delivered_level`). The package docstring describes the walk."""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from ...errors import InfeasibleError, SolverError
from .reconstruct import (
    ControllerProblem,
    Level,
    Walk,
    level_failure,
    level_step,
    verify_level,
)

__all__ = ["reach_target", "delivered_level"]


def _homotopy(step, gamma_opt: float, gamma_b: float, *, e0: float | None = None,
              ratio: float = 0.1, max_steps: int = 24, max_first_failures: int = 6,
              confirm=None) -> tuple[Level | None, list[dict[str, Any]]]:
    """Walk γ = (1 + e)·γ_opt from ``e0`` down to the target ``γ_b``.

    ``step(γ)`` returns ``(verified result or None, reason of a failure)``. ``e0`` defaults
    to the target's ``e`` divided by ``ratio`` (at most 1): one solve well inside the
    feasible set,
    whose solution gives the coordinates (and the trust region) of the next one.

    While no level has been reached, each failure moves 4× further from γ_opt (at most
    ``max_first_failures`` times). After the first success the next level is
    ``e·r`` (``r = ratio`` at first); a failure retries from the last success with ``r``
    square-rooted (a shorter step) — or, when that would repeat the failed level, the
    geometric midpoint between it and the last success — and a success squares ``r`` back
    (down to ``ratio``). The walk stops at the target, when ``r`` exceeds 0.95, or after
    ``max_steps`` solves.

    ``confirm(out)``, if given, is asked before the walk retries from a level reached
    provisionally (``step`` may accept intermediate levels on a cheap check): a level it
    rejects is marked failed in the log and the walk steps back to the one before.
    """
    target = gamma_b / gamma_opt - 1.0 if gamma_opt > 0 else 0.0
    if e0 is None:
        e0 = min(1.0, target / ratio) if target > 0 else 1.0
    e_ok = None
    e = max(e0, target)
    r = ratio
    best = None
    first_failures = 0
    log: list[dict[str, Any]] = []
    stack: list[tuple[float, Level, int]] = []  # levels reached: (e, out, log index)
    for _ in range(max_steps):
        g = gamma_opt * (1.0 + e) if e > target else gamma_b
        out, reason = step(g)
        log.append({"gamma": g, "ok": out is not None,
                    **({"reason": reason} if out is None
                       else {"gamma_verified": out.gamma_verified})})
        if out is not None:
            best, e_ok = out, e
            stack.append((e, out, len(log) - 1))
            if e <= target:
                break
            r = max(ratio, r * r)
            e = max(target, e_ok * r)
            continue
        e_failed = e
        if confirm is not None and stack:
            while stack and not confirm(stack[-1][1]):
                e_rej, _, k = stack.pop()
                log[k]["ok"] = False
                log[k]["reason"] = ("verification failed when the walk had to step back "
                                    "to this level")
                e_failed = max(e_failed, e_rej)
            if stack:
                e_ok, best = stack[-1][0], stack[-1][1]
            else:  # every level reached so far is rejected: start further out
                e_ok, best = None, None
                e = e_failed
        if e_ok is None:
            # no level reached yet: 4× further from γ_opt (in the coordinates the failed
            # solve left), at most ``max_first_failures`` times
            first_failures += 1
            if first_failures > max_first_failures:
                break
            e = 4.0 * e if e > 0 else 0.01
            continue
        r = math.sqrt(r)
        e = max(target, e_ok * r)
        if e <= e_failed * (1 + 1e-12):  # would repeat the failed level
            e = math.sqrt(e_ok * e_failed) if e_failed > 0 else 0.5 * e_ok
            r = e / e_ok
        if r > 0.95:
            break
    return best, log


def reach_target(cp: ControllerProblem,
                 stages: list[dict[str, Any]]) -> tuple[Level | None, list[dict[str, Any]]]:
    """Walk to ``cp.gamma_b`` (:func:`_homotopy` over :func:`level_step`); the lowest
    level whose controller verifies, and the walk's log (each solve's result is appended
    to ``stages``).

    Intermediate levels are only checked for stability on the way; if none of the levels
    reached verifies, the walk is repeated verifying every level, so that failures move
    it further from γ_opt. If that finds none either, a last walk starts afresh (identity
    coordinates, every level verified) at ``2·γ_opt``: the coordinates failed solves
    leave behind can keep a walk from every level (``"rescue"`` in its log entries).
    """
    walk = Walk(G=np.eye(cp.n), rho=1e-6, stages=stages)

    def step(gam):
        return level_step(cp, walk, gam)

    def verified(lvl: Level) -> bool:
        return verify_level(cp, lvl) is None

    def walk_once(e0=None):
        return _homotopy(step, cp.gamma_opt, cp.gamma_b, e0=e0, ratio=cp.ratio,
                         confirm=verified, max_first_failures=cp.climbs)[1]

    def restart(e0, tag):
        walk.G, walk.rho, walk.eager = np.eye(cp.n), 1e-6, True
        walk.successes.clear()
        log = [{**entry, tag: True} for entry in walk_once(e0)]
        return next((lvl for lvl in reversed(walk.successes) if verified(lvl)), None), log

    hlog = walk_once()
    best = next((lvl for lvl in reversed(walk.successes) if verified(lvl)), None)
    if best is None and walk.successes:
        best, log = restart(None, "eager")
        hlog += log
    if best is None:
        best, log = restart(1.0, "rescue")
        hlog += log
    for entry in hlog:  # the log says what the verification found
        match = [o for o in walk.successes if o.gamma_target == entry["gamma"]]
        if not (entry["ok"] and match):
            continue
        o = match[-1]
        entry["gamma_verified"] = o.gamma_verified  # None: never needed
        why = level_failure(o) if o.verification is not None else None
        if why:
            entry["ok"] = False
            entry["reason"] = why
    return best, hlog


def delivered_level(cp: ControllerProblem, best: Level | None, hlog: list[dict[str, Any]],
                    *, explicit_gamma: bool, backoff: float) -> float:
    """The level of the controller delivered; :class:`SolverError` without one, and when
    it misses the target, :class:`InfeasibleError` for an explicit ``gamma`` or else a
    warning (the backoff achieved is reported)."""
    if best is None:
        raise SolverError(
            "no controller could be reconstructed from the LMI solutions",
            status="reconstruction_failed", details={"gamma_opt": cp.gamma_opt,
                                                     "homotopy": hlog,
                                                     "w_split": cp.w_scale != 1.0},
            hint="a larger backoff, scale=True, or another solver")
    reached = best.gamma_target
    if reached > cp.gamma_b * (1 + 1e-12):
        if explicit_gamma:
            raise InfeasibleError(
                f"could not construct a controller at gamma={cp.gamma_b:.6g} "
                f"(gamma_opt={cp.gamma_opt:.6g}); the lowest level reached is {reached:.6g}",
                status="reconstruction_failed", details={"homotopy": hlog},
                hint="a larger gamma")
        warnings.warn(
            f"lmi_gimc: the controller for backoff {backoff:g} could not be built "
            f"reliably (the near-optimal controllers are too ill-conditioned); "
            f"delivered the one for backoff {reached / cp.gamma_opt - 1:.3g} "
            f"(see info['backoff_achieved'])", stacklevel=4)
    return reached
