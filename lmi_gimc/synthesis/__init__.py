"""H∞ synthesis methods behind one entry point, :func:`hinfsyn`.

Each method lives in its own module and returns the same :class:`Design`:

* ``"lmi"`` — bounded-real-lemma LMIs in elimination form, cvxpy + Clarabel
  (:mod:`lmi_gimc.synthesis.lmi`); handles singular problems (D12 or D21 rank deficient).
* ``"riccati"`` — Glover–Doyle γ-iteration on two Riccati equations, pure scipy
  (:mod:`lmi_gimc.synthesis.riccati`); regular problems only, or openly regularised.
* ``"youla"`` — Q as a combination of stable basis functions on a frequency grid, around
  an observer-based H2 central controller, a second-order-cone program with exact-norm grid
  refinement (:mod:`lmi_gimc.synthesis.youla`); every stabilisable generalized plant.

H2 synthesis is :func:`lmi_gimc.synthesis.h2.h2syn` (``lmi_gimc.h2syn``).
The solver layer the convex methods share (SDP/SOCP data -> Clarabel or cvxpy, statuses,
retries) is :mod:`lmi_gimc.synthesis.conic`.
"""

from __future__ import annotations

import warnings
from importlib import import_module

from ..errors import OptionError
from ..outcome import record_warnings
from .certificates import BoundedRealCertificate, Certificate, CertificateCheck
from .result import Design, SolveStats, verify_controller

__all__ = ["hinfsyn", "Design", "SolveStats", "Certificate", "CertificateCheck",
           "BoundedRealCertificate", "verify_controller", "METHODS", "method_function"]

#: method name -> (module, function)
METHODS = {
    "lmi": ("lmi_gimc.synthesis.lmi", "hinfsyn_lmi"),
    "riccati": ("lmi_gimc.synthesis.riccati", "hinfsyn_riccati"),
    "youla": ("lmi_gimc.synthesis.youla", "hinfsyn_youla"),
}


def hinfsyn(P, nmeas: int, ncon: int, method: str = "lmi", **options) -> Design:
    """Synthesise an H∞ controller for the generalized plant ``P``.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Number of measurements y (last outputs) and controls u (last inputs).
    method : {"lmi", "riccati", "youla"}
    **options
        Passed to the method (see :func:`lmi_gimc.synthesis.lmi.hinfsyn_lmi`,
        :func:`lmi_gimc.synthesis.riccati.hinfsyn_riccati`,
        :func:`lmi_gimc.synthesis.youla.hinfsyn_youla`).

    Returns
    -------
    Design
        With the controller (``u = K y``), the method's γ and the exact verified norm;
        ``warnings`` lists what the method warned about (the warnings are also emitted).
    """
    func = method_function(method)
    with record_warnings() as caught:  # thread-safe, unlike warnings.catch_warnings
        design = func(P, nmeas, ncon, **options)
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    design.warnings.extend(dict.fromkeys(str(w.message) for w in caught))
    return design


def method_function(method: str):
    """The synthesis function of ``method`` (:data:`METHODS`); OptionError if unknown."""
    try:
        module_name, func_name = METHODS[method]
    except (KeyError, TypeError):
        raise OptionError(
            f"unknown method {method!r}; choose one of {sorted(METHODS)}") from None
    return getattr(import_module(module_name), func_name)
