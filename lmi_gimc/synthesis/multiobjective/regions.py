"""LMI regions of the complex plane for closed-loop poles (Chilali & Gahinet 1996).

A region ``D = {s : L + M s + Mᵀ s̄ ≺ 0}`` (``L`` symmetric, ``M`` real, both k × k)
contains every eigenvalue of a real matrix ``A`` iff some ``P ≻ 0`` satisfies

    L ⊗ P + M ⊗ (Aᵀ P) + Mᵀ ⊗ (P A) ≺ 0

(Chilali & Gahinet, IEEE TAC 41(3), 1996, Thm 2.2, applied to ``Aᵀ``, which has the same
spectrum). The intersection of regions is imposed with the same ``P``.

Continuous time: the half-plane ``Re s ≤ −α``, the disk ``|s − c| ≤ r`` and the conic
sector of damping ``ζ`` (``|Im s| ≤ −Re s · tan θ``, ``cos θ = ζ``). Discrete time
(sample time ``dt``): ``alpha`` is the image of the half-plane under ``z = e^{s dt}``,
the disk ``|z| ≤ e^{−α dt}`` (exact), and ``radius``/``center`` a disk ``|z − c| ≤ r``
inside the unit circle; a damping sector has no LMI-region image there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import OptionError

__all__ = ["Region", "region_lmis", "region_violation"]


def _number(value, name: str) -> float | None:
    if value is None:
        return None
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise OptionError(f"Region: {name} must be a number, got {value!r}") from None
    if not math.isfinite(out):
        raise OptionError(f"Region: {name} must be finite, got {value!r}")
    return out


@dataclass(frozen=True)
class Region:
    """Closed-loop pole region: the intersection of the regions given.

    Parameters
    ----------
    alpha : float, optional
        Decay rate, ``α ≥ 0``: continuous ``Re s ≤ −α`` (rad/s); discrete
        ``|z| ≤ exp(−α dt)``.
    radius : float, optional
        Disk ``|s − center| ≤ radius`` (rad/s) or ``|z − center| ≤ radius``; positive.
    damping : float, optional
        Minimum damping ratio ``ζ`` in ``[0, 1)`` (continuous time only): the sector
        ``|Im s| ≤ −Re s · tan(arccos ζ)``.
    center : float, default 0.0
        Real centre of the disk.

    Examples
    --------
    >>> Region(alpha=0.5, radius=100.0, damping=0.3).describe(0)
    'Re s <= -0.5, |s| <= 100, damping >= 0.3'
    """

    alpha: float | None = None
    radius: float | None = None
    damping: float | None = None
    center: float = 0.0

    def __post_init__(self):
        alpha, radius = _number(self.alpha, "alpha"), _number(self.radius, "radius")
        damping, center = _number(self.damping, "damping"), _number(self.center, "center")
        if alpha is None and radius is None and damping is None:
            raise OptionError("Region: give at least one of alpha, radius, damping")
        if alpha is not None and alpha < 0:
            raise OptionError(f"Region: alpha must be >= 0 (a decay rate), got {alpha}")
        if radius is not None and radius <= 0:
            raise OptionError(f"Region: radius must be positive, got {radius}")
        if damping is not None and not 0 <= damping < 1:
            raise OptionError(f"Region: damping must be in [0, 1), got {damping}")
        if radius is None and center != 0:
            raise OptionError("Region: center is the centre of the disk; give radius too")
        for name, val in (("alpha", alpha), ("radius", radius), ("damping", damping),
                          ("center", center)):
            object.__setattr__(self, name, val)

    def describe(self, dt) -> str:
        """The region as text, in ``s`` (``dt = 0``) or ``z``."""
        var, parts = ("s" if not dt else "z"), []
        if self.alpha is not None:
            parts.append(f"Re s <= {-self.alpha:g}" if not dt
                         else f"|z| <= {math.exp(-self.alpha * _dt(dt)):.6g}")
        if self.radius is not None:
            c = f" - {self.center:g}" if self.center > 0 else (
                f" + {-self.center:g}" if self.center < 0 else "")
            parts.append(f"|{var}{c}| <= {self.radius:g}")
        if self.damping is not None:
            parts.append(f"damping >= {self.damping:g}")
        return ", ".join(parts)

    def check_time_base(self, dt) -> None:
        """Raise :class:`OptionError` if the region is not an LMI region for this time base."""
        if not dt:
            return
        if self.damping is not None:
            raise OptionError("region: damping has no LMI region in discrete time (the "
                              "image of a sector under z = exp(s dt) is not one); use "
                              "alpha or a disk (radius, center)")
        if self.radius is not None and abs(self.center) + self.radius > 1:
            raise OptionError(f"region: the disk |z - {self.center:g}| <= {self.radius:g} "
                              "is not inside the unit circle")


def _dt(dt) -> float:
    return 1.0 if dt is True else float(dt)


def _disk(center: float, radius: float) -> tuple[np.ndarray, np.ndarray]:
    return (np.array([[-radius, -center], [-center, -radius]]),
            np.array([[0.0, 1.0], [0.0, 0.0]]))


def region_lmis(region: Region, dt) -> list[tuple[np.ndarray, np.ndarray]]:
    """Characteristic matrices ``(L, M)`` of the region's parts, one pair per part."""
    region.check_time_base(dt)
    parts = []
    if region.alpha is not None:
        if not dt:
            parts.append((np.array([[2.0 * region.alpha]]), np.array([[1.0]])))
        else:
            parts.append(_disk(0.0, math.exp(-region.alpha * _dt(dt))))
    if region.radius is not None:
        parts.append(_disk(region.center, region.radius))
    if region.damping is not None:
        theta = math.acos(region.damping)
        s, c = math.sin(theta), math.cos(theta)
        parts.append((np.zeros((2, 2)), np.array([[s, c], [-c, s]])))
    return parts


def region_violation(region: Region, poles: np.ndarray, dt) -> np.ndarray:
    """Signed distance of each pole outside the region (≤ 0 inside), same units as poles.

    The largest over the region's parts of: ``Re λ + α`` (continuous) or
    ``|λ| − e^{−α dt}`` (discrete); ``|λ − c| − r``; ``Re λ sin θ + |Im λ| cos θ``
    (distance to the sector's boundary lines).
    """
    lam = np.asarray(poles, dtype=complex).ravel()
    parts = [np.full(lam.shape, -np.inf)]
    if region.alpha is not None:
        parts.append(lam.real + region.alpha if not dt
                     else np.abs(lam) - math.exp(-region.alpha * _dt(dt)))
    if region.radius is not None:
        parts.append(np.abs(lam - region.center) - region.radius)
    if region.damping is not None:
        theta = math.acos(region.damping)
        parts.append(lam.real * math.sin(theta) + np.abs(lam.imag) * math.cos(theta))
    return np.max(np.vstack(parts), axis=0)
