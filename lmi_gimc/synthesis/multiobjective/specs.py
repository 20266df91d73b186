"""Performance channels of a generalized plant: H∞ and H2 specifications.

A channel is named by indices into the exogenous inputs ``w`` (the first
``P.ninputs − ncon`` inputs of P) and the performance outputs ``z`` (the first
``P.noutputs − nmeas`` outputs); ``None`` selects all of them. The closed-loop map of the
channel is ``lft(P, K)[z, w]`` (python-control's positive feedback ``u = K y``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import OptionError
from ...systems import PlantBlocks, as_statespace, partition, ss_matrices, statespace

__all__ = ["Hinf", "H2", "Spec", "ChannelBlocks", "channel_blocks", "channel_map",
           "subplant", "FixedGain", "fixed_gain", "channel_fixed_gain", "VANISH_RTOL"]

#: a block vanishes at a point when its value there is below this fraction of the terms
#: it is the sum of (``C (s0 I − A)⁻¹ B`` and ``D``): a cancellation to rounding, a
#: structural zero, not a zero of the plant near the point
VANISH_RTOL = 1e-10


def _indices(value, name: str) -> tuple[int, ...] | None:
    if value is None:
        return None
    items = [value] if np.isscalar(value) else list(value)
    if not items:
        raise OptionError(f"{name}: empty channel (give at least one index, or None for all)")
    out = []
    for item in items:
        if isinstance(item, bool) or not float(item).is_integer() or int(item) < 0:
            raise OptionError(f"{name}: indices must be integers >= 0, got {item!r}")
        out.append(int(item))
    if len(set(out)) != len(out):
        raise OptionError(f"{name}: repeated index in {out}")
    return tuple(out)


def _bound(value, kind: str) -> float | None:
    if value is None:
        return None
    try:
        bound = float(value)
    except (TypeError, ValueError):
        raise OptionError(f"{kind} bound: expected a number, got {value!r}") from None
    if not math.isfinite(bound) or bound <= 0:
        raise OptionError(f"{kind} bound must be positive and finite, got {value!r}")
    return bound


@dataclass(frozen=True)
class _Channel:
    w: tuple[int, ...] | None = None
    z: tuple[int, ...] | None = None
    bound: float | None = None

    kind = "channel"

    def __post_init__(self):
        object.__setattr__(self, "w", _indices(self.w, f"{self.kind}: w"))
        object.__setattr__(self, "z", _indices(self.z, f"{self.kind}: z"))
        object.__setattr__(self, "bound", _bound(self.bound, self.kind))

    @property
    def label(self) -> str:
        """``"Hinf(w=[0], z=[0, 1])"``: the channel, without its bound."""
        def show(idx):
            return "all" if idx is None else str(list(idx))
        return f"{self.kind}(w={show(self.w)}, z={show(self.z)})"


@dataclass(frozen=True)
class Hinf(_Channel):
    """H∞ channel ``w[w] -> z[z]``; ``bound`` the required ``‖T_zw‖∞`` (constraints).

    Parameters
    ----------
    w, z : int, sequence of int, or None
        Indices into the exogenous inputs and the performance outputs of P (``None``: all).
    bound : float, optional
        Positive bound on the H∞ norm; required for a constraint, absent for the objective.

    Examples
    --------
    >>> Hinf(w=[0], z=[0, 1], bound=2.0).label
    'Hinf(w=[0], z=[0, 1])'
    """

    kind = "Hinf"


@dataclass(frozen=True)
class H2(_Channel):
    """H2 channel ``w[w] -> z[z]``; ``bound`` the required ``‖T_zw‖₂`` (constraints).

    In continuous time the closed-loop feedthrough of the channel must vanish (else the H2
    norm is infinite): ``D11[z, w] = 0`` is required and ``D12[z] D_K D21[:, w] = 0`` is
    imposed on the controller. In discrete time the norm is
    ``(Σ_k trace(h_kᵀ h_k))^½`` over the impulse response samples (no ``dt`` factor) and
    any feedthrough is allowed.
    """

    kind = "H2"


Spec = Hinf | H2


@dataclass(frozen=True)
class ChannelBlocks:
    """State-space data of one channel of a generalized plant (``D22`` not included).

    Shapes: ``B1 (n, nw_c)``, ``C1 (nz_c, n)``, ``D11 (nz_c, nw_c)``, ``D12 (nz_c, nu)``,
    ``D21 (ny, nw_c)``.
    """

    spec: Spec
    w: tuple[int, ...]
    z: tuple[int, ...]
    B1: np.ndarray
    C1: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray


def _resolve(idx, size: int, name: str, label: str) -> tuple[int, ...]:
    if idx is None:
        return tuple(range(size))
    bad = [i for i in idx if i >= size]
    if bad:
        raise OptionError(f"{label}: {name} index {bad[0]} out of range (P has {size} "
                          f"{'exogenous inputs' if name == 'w' else 'performance outputs'})")
    return tuple(idx)


def channel_blocks(spec: Spec, b: PlantBlocks, *, where: str = "") -> ChannelBlocks:
    """The blocks of channel ``spec`` of the plant ``b``; indices checked against it.

    Raises :class:`OptionError` naming ``where`` (e.g. ``"constraints[1]"``) for an index
    out of range, and for a continuous-time H2 channel with ``D11[z, w] ≠ 0``.
    """
    label = f"{where}: {spec.label}" if where else spec.label
    w = _resolve(spec.w, b.nw, "w", label)
    z = _resolve(spec.z, b.nz, "z", label)
    ch = ChannelBlocks(spec, w, z, b.B1[:, w], b.C1[z, :], b.D11[np.ix_(z, w)],
                       b.D12[z, :], b.D21[:, w])
    if isinstance(spec, H2) and not b.dt:
        scale = max(1.0, float(np.max(np.abs(b.D11), initial=0.0)))
        if np.max(np.abs(ch.D11), initial=0.0) > 1e-12 * scale:
            raise OptionError(
                f"{label}: D11 of the channel is nonzero; an H2 channel needs zero "
                "feedthrough in closed loop (its H2 norm is infinite otherwise): choose "
                "outputs z and inputs w with D11[z, w] = 0, or bound the channel in H∞")
    return ch


def channel_map(closed_loop, ch: ChannelBlocks):
    """The closed-loop map ``w[ch.w] -> z[ch.z]`` of ``closed_loop = lft(P, K)``."""
    A, B, C, D = ss_matrices(as_statespace(closed_loop))
    w, z = list(ch.w), list(ch.z)
    return statespace(A, B[:, w], C[z, :], D[np.ix_(z, w)], closed_loop.dt)


def subplant(P, nmeas: int, ncon: int, ch: ChannelBlocks):
    """P restricted to the channel's ``w`` inputs and ``z`` outputs (plus u, y)."""
    A, B, C, D = ss_matrices(P)
    nw, nz = P.ninputs - ncon, P.noutputs - nmeas
    cols = list(ch.w) + list(range(nw, P.ninputs))
    rows = list(ch.z) + list(range(nz, P.noutputs))
    return statespace(A, B[:, cols], C[rows, :], D[np.ix_(rows, cols)], P.dt)


@dataclass(frozen=True)
class FixedGain:
    """A channel's gain that no stabilising controller changes: ``gain = σ_max(P11(s0))``
    at the boundary point ``point`` ("s = 0", "s = inf", "z = 1", "z = -1") where the
    channel's ``P12`` or ``P21`` (``vanishing``) is zero."""

    gain: float
    point: str
    vanishing: str


def _roll_off(b: PlantBlocks) -> float:
    """``ω_h = 10 ρ(A)`` (1 rad/s for ``ρ(A) = 0``): where the dynamics roll off."""
    rho = float(np.max(np.abs(np.linalg.eigvals(b.A)))) if b.n else 0.0
    return 10.0 * rho if rho > 0 else 1.0


def _block(b: PlantBlocks, C, B, D, s, wh: float = 1.0):
    """``(C (sI − A)⁻¹ B + D, size of its terms)`` at ``s``: the size is
    ``‖|C| |X| + |D|‖`` (elementwise magnitudes, ``X = (sI − A)⁻¹ B``), what the sum
    would be without cancellation. At ``inf`` the value is ``D``, against the dynamics'
    gain ``σ̄(C (jω_h I − A)⁻¹ B)`` at ``wh`` (:func:`_roll_off`): a quantity of the
    transfer function, not of the realisation. None where A has a pole at ``s``."""
    nrm = np.linalg.norm
    if s == math.inf:
        if not b.n:
            return np.asarray(D, dtype=complex), nrm(D, 2)
        roll = nrm(C @ np.linalg.solve(1j * wh * np.eye(b.n) - b.A, B), 2)
        return np.asarray(D, dtype=complex), roll + nrm(D, 2)
    if not b.n:
        return np.asarray(D, dtype=complex), nrm(D, 2)
    M = s * np.eye(b.n) - b.A
    if np.linalg.cond(M) > 1e12:
        return None
    X = np.linalg.solve(M, B)
    return C @ X + D, nrm(np.abs(C) @ np.abs(X) + np.abs(D), 2)


def fixed_gain(b: PlantBlocks, ch: ChannelBlocks) -> FixedGain | None:
    """The largest controller-independent gain of the channel on the stability boundary.

    Where the channel's ``P12`` or ``P21`` vanishes at a boundary point ``s0`` (``s = 0`` or
    ``∞``; ``z = ±1``), ``T_zw(s0) = P11(s0) + P12 R P21 = P11(s0)`` for every internally
    stabilising controller (``R = K (I − P22 K)⁻¹`` is then stable, hence finite at
    ``s0``): ``‖T_zw‖∞ ≥ σ_max(P11(s0))`` whatever the design. None when there is no
    such point with a nonzero gain.
    """
    points = ((1.0, "z = 1"), (-1.0, "z = -1")) if b.dt else ((0.0, "s = 0"),
                                                               (math.inf, "s = inf"))
    blocks = {"P12": (ch.C1, b.B2, ch.D12), "P21": (b.C2, ch.B1, ch.D21)}
    wh = _roll_off(b)
    best = None
    for s0, where in points:
        p11 = _block(b, ch.C1, ch.B1, ch.D11, s0, wh)
        if p11 is None:
            continue
        for name, (C, B, D) in blocks.items():
            val = _block(b, C, B, D, s0, wh)
            if val is None or np.linalg.norm(val[0], 2) > VANISH_RTOL * val[1]:
                continue
            gain = float(np.linalg.norm(p11[0], 2))
            if gain > 0 and (best is None or gain > best.gain):
                best = FixedGain(gain, where, name)
    return best


def channel_fixed_gain(P, nmeas: int, ncon: int, spec: Spec) -> FixedGain | None:
    """:func:`fixed_gain` of the channel ``spec`` of the generalized plant ``P``: a lower
    bound on its closed-loop H∞ norm that holds for every stabilising controller.

    Examples
    --------
    >>> import control as ct
    >>> P = ct.ss([[-1.0]], [[0.0, 1.0]], [[1.0], [0.0]], [[1.0, 0.0], [1.0, 0.0]])
    >>> channel_fixed_gain(P, 1, 1, Hinf()).point     # P21 = 1, P12 = 1/(s+1)
    's = inf'
    """
    b = partition(P, nmeas, ncon)
    return fixed_gain(b, channel_blocks(spec, b))
