"""Multiobjective synthesis: H∞ and H2 channels and pole regions (state-space LMIs).

:func:`multiobjective` minimises one channel's H∞ or H2 norm subject to H∞/H2 bounds on
other channels and to an LMI pole region, by the Scherer–Gahinet–Chilali change of
variables with one common Lyapunov matrix (conservative; docs/multiobjective.md).
Modules: :mod:`.specs` (channels), :mod:`.regions` (LMI regions), :mod:`.sgc` (the change
of variables and the LMIs), :mod:`.program` (the two SDPs), :mod:`.recovery` (the
controller), :mod:`.verification` (exact norms, poles), :mod:`.result` (typed results).
"""

from __future__ import annotations

from .design import METHODS, multiobjective
from .regions import Region
from .result import ChannelResult, MultiobjectiveDesign, RegionCheck
from .specs import H2, FixedGain, Hinf, channel_fixed_gain
from .verification import h2_norm

__all__ = ["multiobjective", "METHODS", "Hinf", "H2", "Region", "ChannelResult",
           "RegionCheck", "MultiobjectiveDesign", "h2_norm", "FixedGain", "channel_fixed_gain"]
