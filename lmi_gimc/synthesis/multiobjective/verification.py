"""Independent verification of a multiobjective design: exact norms and pole locations.

Nothing here uses the LMI solution: the closed loop is ``lft(P, K)``, each channel's H∞
norm comes from :func:`lmi_gimc.hinf_norm`, its H2 norm from a Gramian
(:func:`h2_norm`), and the poles are the eigenvalues of the closed-loop realisation.
"""

from __future__ import annotations

import math

import numpy as np

from ...norms import hinf_norm
from ...systems import as_statespace, is_continuous, poles, ss_matrices, statespace
from ..h2 import h2_norm as gramian_h2_norm
from .regions import Region, region_violation
from .result import ChannelResult, RegionCheck
from .specs import H2, ChannelBlocks, channel_map

__all__ = ["h2_norm", "check_channel", "check_region", "NORM_RTOL", "EXACT_RTOL",
           "REGION_RTOL"]

#: relative excess of an exact norm over its bound still counted as satisfied: the LMI
#: solver meets its constraints to ~1e-8 relative, the exact norms are good to ~1e-10
NORM_RTOL = 1e-6
#: relative excess of a constraint's exact norm over its bound up to which a Youla-route
#: design counts as meeting it exactly (the rounding of the exact norms); a verified
#: design above it is moved towards θ = 0
#: (:func:`~.youla_route.towards_zero`)
EXACT_RTOL = 1e-9
#: relative (to max(|λ|, size of the region)) distance outside the region still inside
REGION_RTOL = 1e-6


def h2_norm(sys, *, feedthrough_tol: float = 1e-10) -> float:
    """H2 norm of a stable system (:func:`lmi_gimc.h2_norm`, Gramians), with a tolerance
    on the continuous-time feedthrough.

    A continuous-time ``D`` with ``max |D| ≤ feedthrough_tol`` counts as zero (the
    closed-loop feedthrough of an H2 channel is zero only to rounding); a larger one has
    infinite H2 norm. Discrete time: the impulse response's energy summed over samples,
    without a ``dt`` factor (MATLAB's ``norm(sys, 2)``). ``inf`` for an unstable
    realisation. Units: those of the output per unit white-noise intensity of the input.

    Examples
    --------
    >>> import control as ct
    >>> round(h2_norm(ct.ss([[-2.0]], [[1.0]], [[1.0]], [[0.0]])), 12)   # 1/sqrt(2·2)
    0.5
    """
    ss = as_statespace(sys, name="sys")
    A, B, C, D = ss_matrices(ss)
    if is_continuous(ss):
        if np.max(np.abs(D), initial=0.0) > feedthrough_tol:
            return math.inf
        ss = statespace(A, B, C, np.zeros_like(D), ss.dt)
    return gramian_h2_norm(ss)


def check_channel(closed_loop, ch: ChannelBlocks, role: str, bound: float) -> ChannelResult:
    """The exact norm of one channel of ``closed_loop`` against ``bound``."""
    G = channel_map(closed_loop, ch)
    if isinstance(ch.spec, H2):
        norm, peak = h2_norm(G), None
    else:
        norm, peak = hinf_norm(G, return_frequency=True)
        norm, peak = float(norm), float(peak)
    satisfied = bool(math.isfinite(norm) and norm <= bound * (1 + NORM_RTOL))
    return ChannelResult(ch.spec, role, float(bound), float(norm), peak, satisfied)


def check_region(region: Region, closed_loop) -> RegionCheck:
    """Every closed-loop eigenvalue against the region (tolerance :data:`REGION_RTOL`)."""
    lam = poles(closed_loop)
    dt = 0 if is_continuous(closed_loop) else closed_loop.dt
    viol = region_violation(region, lam, dt)
    size = max(region.alpha or 0.0, region.radius or 0.0)
    scale = np.maximum(np.abs(lam), size)
    worst = float(np.max(viol)) if viol.size else -math.inf
    ok = bool(np.all(viol <= REGION_RTOL * np.maximum(scale, 1e-300)))
    return RegionCheck(region, region.describe(dt), lam, worst, REGION_RTOL, ok)
