"""From a Problem to a verified, analysed design: the one path every command takes.

:func:`design_problem` designs the GIMC Youla parameter Q when the problem has an outer
controller K0 (:func:`lmi_gimc.gimc_design.design_gimc`), and otherwise the plain
mixed-sensitivity controller K of the plant and its weights
(:class:`MixedSensitivityDesign`). Both results carry the same analysis vocabulary
(``kind``, ``summary()``, ``responses``, ``implementability``) so the CLI, the report and
the exports treat them alike. Numerics only: no printing, no files.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import control as ct
import numpy as np

from .gimc import (
    GimcLoop,
    Implementability,
    RobustStability,
    gimc_closed_loop,
    implementability,
    json_number,
    robust_stability,
)
from .gimc_design import (
    GimcDesign,
    design_fields,
    design_gimc,
    info_fields,
    peak_control,
    pole_list,
    synthesize_problem,
)
from .problem import Problem
from .simulate import TimeResponse, simulate
from .synthesis import Design
from .systems import analysis_grid, as_statespace, statespace

__all__ = ["design_problem", "MixedSensitivityDesign", "FeedbackLoop"]


@dataclass(frozen=True)
class FeedbackLoop(GimcLoop):
    """The one-degree-of-freedom loop ``u = K (r − y)`` around ``G`` (``K`` in the ``K0``
    slot, no Q and no internal model, so ``G`` may be unstable).

    Same ports as :class:`lmi_gimc.GimcLoop`: inputs ``[r; d; d_u]``, outputs
    ``[y; u; f]``, where the residual rows ``f`` are identically zero.
    """

    def closed_loop(self, G=None) -> ct.StateSpace:
        Gs = as_statespace(self.G_N if G is None else G, name="G")
        CL = gimc_closed_loop(Gs, Gs, self.K0, None)
        # states [G, K, internal model]: with no Q nothing but f reads the model's states
        keep = Gs.nstates + as_statespace(self.K0, name="K").nstates
        ny = Gs.noutputs
        C = np.asarray(CL.C, dtype=float)[:, :keep].copy()
        D = np.asarray(CL.D, dtype=float).copy()
        C[-ny:] = 0.0
        D[-ny:] = 0.0
        return statespace(np.asarray(CL.A)[:keep, :keep], np.asarray(CL.B)[:keep], C, D,
                          CL.dt)


@dataclass
class MixedSensitivityDesign:
    """A plain mixed-sensitivity design ``u = K (r − y)`` (no K0) and its analysis.

    ``design`` is the verified :class:`~lmi_gimc.synthesis.Design` of
    ``mixed_sensitivity_plant(G, W1, W2, W3)`` (``lft(P, K) = [W1 S; W2 K S; W3 T]``).
    Analysis results are computed on first access and cached on the object.
    """

    problem: Problem
    method: str
    design: Design
    #: analysis frequencies (rad/s); default :func:`lmi_gimc.systems.analysis_grid`
    omega: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.omega is None:
            self.omega = analysis_grid(self.problem.dt)

    @property
    def kind(self) -> str:
        return "mixed_sensitivity"

    @property
    def controller(self) -> ct.StateSpace:
        """K with ``u = K (r − y)``."""
        return self.design.controller

    @cached_property
    def loop(self) -> FeedbackLoop:
        return FeedbackLoop(as_statespace(self.problem.plant), self.controller, None)

    @cached_property
    def robust_stability(self) -> RobustStability | None:
        """Small-gain test of the problem's multiplicative uncertainty (None without one)."""
        unc = self.problem.uncertainty
        if unc is None:
            return None
        return robust_stability(self.loop, weight=unc.weight, bound=unc.bound)

    @cached_property
    def responses(self) -> dict[str, TimeResponse]:
        """The scenario's nominal response, under the key ``"K"``."""
        return {"K": simulate(self.loop, self.problem.scenario)}

    @cached_property
    def implementability(self) -> Implementability:
        return implementability(self.controller, self.design.plant,
                                peak_control=peak_control(self.responses["K"]), name="K")

    def summary(self) -> dict[str, Any]:
        """Plain-data summary (JSON-serialisable) of the design and its analysis."""
        rs = self.robust_stability
        return {
            "problem": self.problem.name,
            "kind": self.kind,
            "method": self.method,
            **design_fields(self.design),
            "peak_frequency": json_number(self.design.peak_frequency),
            "K_order": int(self.controller.nstates),
            "K_poles": pole_list(self.controller),
            "robust_stability": None if rs is None else rs.to_dict(),
            "tracking": {k: {m: json_number(x) for m, x in r.metrics.items()}
                         for k, r in self.responses.items()},
            "implementability": self.implementability.to_dict(),
            "info": info_fields(self.design),
        }


def design_problem(problem: Problem, method: str = "lmi", *, form: str | None = None,
                   **options) -> GimcDesign | MixedSensitivityDesign:
    """Design ``problem`` with ``method``: GIMC when it has a K0, else plain mixed sensitivity.

    The one path from a Problem to a design: the CLI, the report, :func:`lmi_gimc.compare`
    and :func:`lmi_gimc.run_sweep` call it; its GIMC branch is :func:`lmi_gimc.design_gimc`,
    and both branches build the plant and read the problem's ``[design]`` table through
    :func:`lmi_gimc.gimc_design.synthesize_problem`, so the table applies the same way
    everywhere.

    Parameters
    ----------
    problem : Problem
    method : str
        ``"lmi"``, ``"riccati"``, ``"youla"``, or ``"package.module:function"`` (see
        :func:`lmi_gimc.gimc_design.synthesis_function`).
    form : {"open", "closed"} or None
        GIMC Q-design form (see :func:`lmi_gimc.gimc_plant`); only for problems with a K0.
    **options
        Passed to the synthesis method (e.g. ``backoff``; ``regularize`` for Riccati).
        For ``method="youla"`` on a GIMC problem the ``[design.youla]`` specifications
        are used unless ``specs=`` is given.

    Returns
    -------
    GimcDesign or MixedSensitivityDesign
        Verified (``.design.verified``) and analysed on demand.

    Raises
    ------
    ProblemError
        ``form`` given for a problem without K0, or a ``[design.youla]`` table (its
        specifications are about the GIMC parameter Q) on such a problem.
    OptionError
        An unknown method.
    """
    if problem.K0 is not None:
        return design_gimc(problem, method, form=form, **options)
    design = synthesize_problem(problem, method, form=form, **options)
    return MixedSensitivityDesign(problem=problem, method=method, design=design)
