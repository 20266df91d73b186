"""H∞ synthesis by bounded-real-lemma LMIs in elimination form (cvxpy, Clarabel by default).

Layout
------
One module per stage, each a function from typed values to typed values:

* :mod:`.structure` — plant balancing, the projected LMIs and their limit forms
  (:func:`~.structure.design_plant` -> :class:`~.structure.DesignPlant`);
* :mod:`.gamma` — γ_opt: equilibration, rescaling passes, certified bounds, selection
  (:func:`~.gamma.gamma_stage` -> :class:`~.gamma.GammaStage`);
* :mod:`.reconstruct` — one controller level: full-information or (R, S) steps, the
  controller LMI, the map back to the original plant, verification
  (:func:`~.reconstruct.level_step` -> :class:`~.reconstruct.Level`);
* :mod:`.homotopy` — the walk in γ down to the target and the level delivered;
* :mod:`.synthesizer` — :class:`LmiSynthesizer`, :func:`compiled_lmi`, :func:`hinfsyn_lmi`;
* :mod:`.algebra` — linear-algebra helpers.

The solver plumbing (cvxpy and direct Clarabel SDPs, statuses, retries, the cache) is
:mod:`lmi_gimc.synthesis.conic`, shared with the other convex methods.

The method — the LMIs, the passes, the reconstruction, the solver statuses — is described
in ``docs/lmi.md`` (with the measurements behind its choices).

References
----------
P. Gahinet and P. Apkarian, "A linear matrix inequality approach to H∞ control",
Int. J. Robust Nonlinear Control 4 (1994) 421–448.
T. Iwasaki and R. E. Skelton, "All controllers for the general H∞ control problem: LMI
existence conditions and state space formulas", Automatica 30 (1994) 1307–1317.
"""

from __future__ import annotations

from ..conic import DEFAULT_SOLVER, sdp_solvers
from .synthesizer import (
    IPM_MIN_STATES,
    LmiSynthesizer,
    clear_cache,
    compiled_lmi,
    hinfsyn_lmi,
)

__all__ = [
    "hinfsyn_lmi",
    "IPM_MIN_STATES",
    "LmiSynthesizer",
    "compiled_lmi",
    "sdp_solvers",
    "DEFAULT_SOLVER",
    "clear_cache",
]
