"""The bilinear (Cayley) map between discrete and continuous time, norm-preserving.

``z = (α + s)/(α − s)`` maps the unit circle onto the imaginary axis
(``e^{jθ} ↔ jω``, ``ω = α·tan(θ/2)``) and the open unit disc onto the open left
half-plane, so it preserves internal stability and the H∞ norm of every closed loop: a
discrete design problem can be solved on its continuous equivalent and the controller
mapped back. ``α = 2/dt`` is Tustin's map (continuous frequencies in rad/s); ``α = 1``
the plain Cayley map.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from .errors import SystemError_
from .systems import as_statespace, is_continuous, ss_matrices, statespace

__all__ = ["bilinear_to_continuous", "bilinear_to_discrete", "tustin_alpha"]


def tustin_alpha(dt) -> float:
    """``2/dt`` for a numeric sampling time, 1 for an unspecified one (``dt=True``)."""
    return 1.0 if dt is True or dt in (None, 0) else 2.0 / float(dt)


def bilinear_to_continuous(sys, alpha: float = 1.0) -> ct.StateSpace:
    """Continuous equivalent of a discrete system by ``z = (α + s)/(α − s)``.

    ``Gc(s) = Gd((α + s)/(α − s))``, so ``Gc(jω) = Gd(e^{jθ})`` with
    ``ω = α·tan(θ/2)`` (θ in rad/sample). Realisation (``E = I + A``)::

        Ac = α E⁻¹(A − I),  Bc = √(2α) E⁻¹B,  Cc = √(2α) C E⁻¹,  Dc = D − C E⁻¹ B.

    Raises
    ------
    SystemError_
        If the system is continuous, or has a pole at (or numerically at) ``z = −1``,
        which maps to ``s = ∞``.
    """
    sys = as_statespace(sys, name="sys")
    if is_continuous(sys):
        raise SystemError_("bilinear_to_continuous expects a discrete-time system")
    A, B, C, D = ss_matrices(sys)
    n = A.shape[0]
    if n == 0:
        return statespace(A, B, C, D, 0)
    E = np.eye(n) + A
    if not np.all(np.isfinite(E)) or np.linalg.cond(E) > 1e12:
        raise SystemError_(
            "the discrete system has a pole at (or numerically at) z = -1, which the "
            "bilinear transform maps to s = infinity; the Riccati method cannot be "
            "applied through this transform (use method='lmi')")
    EiA = np.linalg.solve(E, A - np.eye(n))
    EiB = np.linalg.solve(E, B)
    CEi = np.linalg.solve(E.T, C.T).T
    r = math.sqrt(2.0 * alpha)
    return statespace(alpha * EiA, r * EiB, r * CEi, D - C @ EiB, 0)


def bilinear_to_discrete(sys, dt, alpha: float = 1.0) -> ct.StateSpace:
    """Inverse of :func:`bilinear_to_continuous`: ``Gd(z) = Gc(α(z − 1)/(z + 1))``.

    Realisation (``F = αI − Ac``)::

        Ad = F⁻¹(αI + Ac),  Bd = √(2α) F⁻¹Bc,  Cd = √(2α) Cc F⁻¹,  Dd = Dc + Cc F⁻¹ Bc.

    ``dt`` is the sampling time given to the result (``True`` for unspecified).

    Raises
    ------
    SystemError_
        If the system is discrete, or has a pole at (or numerically at) ``s = α``, which
        maps to ``z = ∞``.
    """
    sys = as_statespace(sys, name="sys")
    if not is_continuous(sys):
        raise SystemError_("bilinear_to_discrete expects a continuous-time system")
    A, B, C, D = ss_matrices(sys)
    n = A.shape[0]
    if n == 0:
        return statespace(A, B, C, D, dt)
    F = alpha * np.eye(n) - A
    if not np.all(np.isfinite(F)) or np.linalg.cond(F) > 1e12:
        raise SystemError_(
            f"the continuous system has a pole at (or numerically at) s = {alpha:g}, which "
            "the inverse bilinear transform maps to z = infinity")
    FiA = np.linalg.solve(F, alpha * np.eye(n) + A)
    FiB = np.linalg.solve(F, B)
    CFi = np.linalg.solve(F.T, C.T).T
    r = math.sqrt(2.0 * alpha)
    return statespace(FiA, r * FiB, r * CFi, D + C @ FiB, dt)
