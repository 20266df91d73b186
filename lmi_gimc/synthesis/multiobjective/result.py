"""Typed results of a multiobjective design: per channel, the region, the whole design."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from ..result import Design
from .regions import Region
from .specs import Spec

__all__ = ["ChannelResult", "RegionCheck", "MultiobjectiveDesign"]


def _num(x) -> float | None:
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)


@dataclass(frozen=True)
class ChannelResult:
    """One channel of the delivered controller.

    Attributes
    ----------
    spec : Hinf or H2
    role : {"objective", "constraint"}
    bound : float
        The level the method certifies for this channel: the constraint's bound, or the
        level the controller was designed for (objective).
    norm : float
        The exact norm of the channel's closed-loop map (H∞ by :func:`lmi_gimc.hinf_norm`,
        H2 by a Gramian), computed from ``lft(P, K)`` only.
    peak_frequency : float or None
        Frequency of the H∞ peak (rad/s); None for H2.
    satisfied : bool
        ``norm ≤ bound·(1 + 1e-6)`` (the relative tolerance covers the LMI solver's).
    """

    spec: Spec
    role: str
    bound: float
    norm: float
    peak_frequency: float | None
    satisfied: bool

    def summary(self) -> dict[str, Any]:
        return {"channel": self.spec.label, "kind": self.spec.kind, "role": self.role,
                "bound": _num(self.bound), "norm": _num(self.norm),
                "peak_frequency": _num(self.peak_frequency), "satisfied": self.satisfied}


@dataclass(frozen=True)
class RegionCheck:
    """The closed-loop poles against the region.

    ``max_violation``: the largest signed distance of a pole outside the region (≤ 0:
    all inside; rad/s in continuous time); ``satisfied`` allows ``tolerance`` relative to
    ``max(|λ|, size of the region)``.
    """

    region: Region
    description: str
    poles: np.ndarray
    max_violation: float
    tolerance: float
    satisfied: bool

    def summary(self) -> dict[str, Any]:
        return {"region": self.description, "max_violation": _num(self.max_violation),
                "fastest_pole": _num(float(np.max(np.abs(self.poles)))
                                     if self.poles.size else 0.0),
                "satisfied": self.satisfied}


@dataclass(frozen=True)
class MultiobjectiveDesign:
    """A verified multiobjective design (Scherer–Gahinet–Chilali state-space LMIs).

    Attributes
    ----------
    method : str
        ``"lmi"``: SGC change of variables, one common Lyapunov matrix.
    plant : control.StateSpace
        The generalized plant (inputs ``[w; u]``, outputs ``[z; y]``).
    nmeas, ncon : int
    controller : control.StateSpace
        Full-order ``K``, ``u = K y`` (positive feedback), closed loop ``lft(P, K)``.
    closed_loop : control.StateSpace
        ``lmi_gimc.lft(P, K)`` (plant states first).
    stable : bool
        Internal stability of ``closed_loop``.
    optimum : float
        The SGC optimum of the objective (stage 1: γ, or ν for H2). With one common
        Lyapunov matrix for every specification it is an **upper bound** on the best
        objective over all controllers that meet the constraints (conservative); with a
        single specification and no region it is the exact optimum.
    optimum_accuracy : float
        Stated absolute accuracy of ``optimum`` as a value of the SGC program.
    target : float
        The objective level the controller was designed for, ``(1 + backoff)·optimum``.
    objective : ChannelResult
    constraints : tuple of ChannelResult
    region : RegionCheck or None
    design : Design or None
        For an H∞ objective, the library's :class:`lmi_gimc.Design` of the objective
        channel (plant ``P`` restricted to its ``w``/``z``), for compare and sweep.
    info : dict
        Solver figures of both stages, timings (s), ``kappa`` (``eig(XY) ≥ κ²``),
        ``cond_factor`` (condition of ``I − XY``), notes.
    """

    method: str
    plant: ct.StateSpace
    nmeas: int
    ncon: int
    controller: ct.StateSpace
    closed_loop: ct.StateSpace
    stable: bool
    optimum: float
    optimum_accuracy: float
    target: float
    objective: ChannelResult
    constraints: tuple[ChannelResult, ...]
    region: RegionCheck | None
    design: Design | None
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def channels(self) -> tuple[ChannelResult, ...]:
        """The objective first, then the constraints in the order given."""
        return (self.objective, *self.constraints)

    @property
    def value(self) -> float:
        """The exact objective norm of the delivered controller."""
        return self.objective.norm

    @property
    def verified(self) -> bool:
        """Stable, every channel within its level and every pole in the region."""
        return bool(self.stable and all(c.satisfied for c in self.channels)
                    and (self.region is None or self.region.satisfied))

    def summary(self) -> dict[str, Any]:
        """Plain-data summary (JSON-serialisable)."""
        return {"method": self.method, "optimum": _num(self.optimum),
                "optimum_accuracy": _num(self.optimum_accuracy), "target": _num(self.target),
                "value": _num(self.value), "stable": self.stable, "verified": self.verified,
                "channels": [c.summary() for c in self.channels],
                "region": None if self.region is None else self.region.summary(),
                "controller_order": int(self.controller.nstates),
                "conservative": bool(self.info.get("conservative", True)),
                "solve_time": _num(self.info.get("solve_time")),
                "total_time": _num(self.info.get("total_time"))}
