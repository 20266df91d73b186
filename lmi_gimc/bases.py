"""Stable orthonormal basis functions for the Youla parameter Q.

A basis is a list of stable scalar transfer functions ``φ_0, φ_1, …, φ_N``; the Youla
method of :mod:`lmi_gimc.synthesis.youla` looks for ``Q = Σ_k Θ_k φ_k`` with real
coefficients (``nu × ny`` matrices for a MIMO Q). Every basis here is

* ``φ_0 = 1`` — the constant (feedthrough) term, so ``Q(∞) = Θ_0`` (continuous time);
* ``φ_1 … φ_N`` — the *states* of a cascade of balanced all-pass (inner) sections driven
  by the input, i.e. ``[φ_1; …; φ_N] = (sI − A)^{-1} B`` (``(zI − A)^{-1} B`` in discrete
  time) with ``A + Aᵀ + B Bᵀ = 0`` (``A Aᵀ + B Bᵀ = I``). The controllability Gramian of
  that realisation is the identity, so ``φ_1 … φ_N`` are orthonormal in H2: these are the
  Takenaka–Malmquist / generalised orthonormal basis functions (Ninness & Gustafsson 1997;
  Heuberger, Van den Hof & Wahlberg, *Modelling and Identification with Rational
  Orthogonal Basis Functions*, Springer 2005, ch. 2).

Because each basis *is* a state-space realisation, ``Q`` is realised exactly from its
coefficients (:meth:`Basis.realize`), never fitted. ``n_functions = N + 1`` counts the
constant term; ``n_states = N`` is the order of a SISO Q.

Classes
-------
Laguerre(pole, order)              continuous, one real pole ``−pole`` repeated ``order`` times
Kautz(wn, zeta, order)             continuous, a complex pair repeated ``order`` times
OrthonormalBasis(poles, repeat=1)  continuous or discrete, a list of stable poles (GOBF)
FIR(order, dt)                     discrete, ``z^{-1} … z^{-order}``
DiscreteLaguerre(pole, order, dt)  discrete, one real pole ``pole ∈ (−1, 1)`` repeated

Pole sets for bases chosen from a problem
-----------------------------------------
stable_image(poles, dt)            unstable poles reflected into the stable region
distinct_poles(poles, rtol)        one representative per cluster of nearby poles
pole_magnitudes(poles, dt)         |p| (continuous) or the equivalent |log z|/dt (rad/s)
fastest_pole(sys)                  the largest of a system's pole magnitudes (0: no poles)
real_poles_at(magnitudes, dt)      stable real poles of given magnitudes (rad/s)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import control as ct
import numpy as np

from .errors import SystemError_
from .systems import poles, sample_time, statespace, step_responses

__all__ = [
    "stable_image",
    "distinct_poles",
    "pole_magnitudes",
    "fastest_pole",
    "real_poles_at",
    "Basis",
    "Laguerre",
    "Kautz",
    "OrthonormalBasis",
    "FIR",
    "DiscreteLaguerre",
]

#: Pole-pair imaginary parts below this (relative to the modulus) are taken as real poles.
_REAL_TOL = 1e-12


class Basis:
    """A cascade of balanced inner sections; the basis functions are its states.

    Subclasses only choose the list of poles. Attributes after construction:

    dt : float
        0 for continuous time, the sampling period (s) for discrete time.
    poles : numpy.ndarray (complex)
        The basis poles, one entry per state (conjugate pairs both listed).
    n_states : int
        ``N``, the number of strictly proper functions (= states of the realisation).
    n_functions : int
        ``N + 1``: the constant term ``φ_0 = 1`` and ``φ_1 … φ_N``.
    """

    def __init__(self, poles: Sequence[complex], dt: float = 0.0):
        dt = _check_dt(dt)
        p = np.atleast_1d(np.asarray(poles, dtype=complex)).ravel()
        if p.size == 0:
            raise SystemError_("a basis needs at least one pole")
        if not np.all(np.isfinite(p)):
            raise SystemError_(f"basis poles must be finite, got {p}")
        sections = _pair_poles(p)
        for q in sections:
            if dt == 0 and not q.real < 0:
                raise SystemError_(
                    f"basis pole {q:.6g} is not stable: continuous-time basis poles need "
                    "a negative real part (Laguerre/Kautz take the pole *magnitude*, e.g. "
                    "Laguerre(pole=50) puts the pole at s = -50)"
                )
            if dt > 0 and not abs(q) < 1:
                raise SystemError_(
                    f"basis pole {q:.6g} is not stable: discrete-time basis poles need "
                    "|z| < 1"
                )
        self.dt = dt
        self._sections = sections
        blocks = [_inner_section(q, dt) for q in sections]
        self._A, self._B, self._Cb, self._Db = _cascade(blocks)
        self.poles = np.concatenate(
            [[q] if abs(q.imag) == 0 else [q, np.conj(q)] for q in sections]
        )

    # -- sizes --------------------------------------------------------------------------
    @property
    def n_states(self) -> int:
        return int(self._A.shape[0])

    @property
    def n_functions(self) -> int:
        return self.n_states + 1

    @property
    def continuous(self) -> bool:
        return self.dt == 0

    # -- realisations -------------------------------------------------------------------
    def statespace(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Realisation of the column of basis functions.

        Returns
        -------
        A : (N, N), B : (N, 1), C : (N+1, N), D : (N+1, 1)
            ``[φ_0; …; φ_N] = C (sI − A)^{-1} B + D`` with ``C = [0; I]``, ``D = [1; 0]``.
        """
        N = self.n_states
        C = np.vstack([np.zeros((1, N)), np.eye(N)])
        D = np.zeros((N + 1, 1))
        D[0, 0] = 1.0
        return self._A.copy(), self._B.copy(), C, D

    def system(self) -> ct.StateSpace:
        """The column of basis functions as a 1-input, ``n_functions``-output system."""
        A, B, C, D = self.statespace()
        return statespace(A, B, C, D, self.dt)

    def realize(self, theta) -> ct.StateSpace:
        """Exact realisation of ``Q = Σ_k Θ_k φ_k``.

        Parameters
        ----------
        theta : array, shape (n_functions,) for a SISO Q or (n_functions, nu, ny)
            Coefficients; ``theta[0]`` multiplies the constant function.

        Returns
        -------
        control.StateSpace
            ``nu × ny`` with ``ny`` copies of the basis chain (one per input of Q), order
            ``ny · n_states``. It is controllable; it is observable (hence minimal) unless
            coefficients vanish — reduce it with
            :func:`lmi_gimc.synthesis.youla.minimal_realization` if needed.
        """
        th = np.asarray(theta, dtype=float)
        if th.ndim == 1:
            th = th[:, None, None]
        if th.ndim != 3 or th.shape[0] != self.n_functions:
            raise SystemError_(
                f"theta must have shape ({self.n_functions},) or ({self.n_functions}, nu, "
                f"ny), got {np.shape(theta)}"
            )
        if not np.all(np.isfinite(th)):
            raise SystemError_("theta contains NaN or inf")
        _, nu, ny = th.shape
        N = self.n_states
        A = np.kron(np.eye(ny), self._A)
        B = np.kron(np.eye(ny), self._B)
        # C[i, j-th chain] = Σ_k θ_k[i, j] e_kᵀ  (state k of chain j is φ_k of input j)
        C = np.zeros((nu, ny * N))
        for j in range(ny):
            C[:, j * N:(j + 1) * N] = th[1:, :, j].T
        D = th[0]
        return statespace(A, B, C, D, self.dt)

    # -- responses ----------------------------------------------------------------------
    def frequency_response(self, omega) -> np.ndarray:
        """Exact values ``φ_k(jω)`` (``φ_k(e^{jω dt})`` in discrete time).

        Parameters
        ----------
        omega : array of rad/s, shape (F,); ``inf`` is allowed in continuous time (the
            high-frequency limit: only ``φ_0 = 1`` survives).

        Returns
        -------
        complex array, shape (F, n_functions)
            Computed from the product formula of the inner cascade (each section's state
            response times the all-pass product of the sections before it), vectorised over
            the frequencies: no linear solve, no Python loop over ω.
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float)).ravel()
        F = w.size
        out = np.zeros((F, self.n_functions), dtype=complex)
        out[:, 0] = 1.0
        finite = np.isfinite(w)
        if not self.continuous and not np.all(finite):
            raise SystemError_("discrete-time basis: frequencies must be finite")
        if not np.any(finite):
            return out
        wf = w[finite]
        s = 1j * wf if self.continuous else np.exp(1j * wf * self.dt)
        all_pass = np.ones_like(s)
        col = 1
        for q in self._sections:
            V, G = _section_response(q, self.dt, s)  # (F, k), (F,)
            k = V.shape[1]
            out[finite, col:col + k] = all_pass[:, None] * V
            all_pass = all_pass * G
            col += k
        return out

    def step_response(self, t) -> np.ndarray:
        """Unit-step responses of the basis functions at the times ``t`` (s).

        Returns an array of shape ``(len(t), n_functions)`` (exact: matrix exponential in
        continuous time; the recursion in discrete time, where ``t`` must be multiples of
        ``dt``).
        """
        A, B, C, D = self.statespace()
        return step_response_ss(A, B, C, D, self.dt, t)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n_functions={self.n_functions}, dt={self.dt})"


class Laguerre(Basis):
    """Continuous-time Laguerre functions ``√(2a)/(s+a) · ((s−a)/(s+a))^{k−1}``.

    Parameters
    ----------
    pole : float
        ``a > 0`` in rad/s; the basis pole is at ``s = −a``.
    order : int
        Number ``N ≥ 1`` of Laguerre functions; ``n_functions = N + 1`` with the constant.
    """

    def __init__(self, pole: float, order: int):
        a = _positive_float(pole, "Laguerre pole")
        N = _positive_int(order, "Laguerre order")
        self.pole = a
        self.order = N
        super().__init__([-a] * N, dt=0.0)

    def __repr__(self) -> str:
        return f"Laguerre(pole={self.pole:g}, order={self.order})"


class Kautz(Basis):
    """Continuous-time two-parameter Kautz functions (one complex pole pair, repeated).

    With ``b = 2ζω_n``, ``c = ω_n²`` and ``d(s) = s² + b s + c``, the pair ``k`` is
    ``√(2b)·s/d · (d(−s)/d(s))^{k−1}`` and ``√(2bc)/d · (d(−s)/d(s))^{k−1}``.

    Parameters
    ----------
    wn : float
        Natural frequency ``ω_n > 0`` of the pole pair (rad/s).
    zeta : float
        Damping ``0 < ζ < 1`` (a complex pair; for ``ζ ≥ 1`` use :class:`OrthonormalBasis`
        with real poles).
    order : int
        Number of pole **pairs** ``N ≥ 1``: ``2N`` strictly proper functions,
        ``n_functions = 2N + 1`` with the constant.
    """

    def __init__(self, wn: float, zeta: float, order: int):
        wn = _positive_float(wn, "Kautz wn")
        zeta = float(zeta)
        if not (math.isfinite(zeta) and 0 < zeta < 1):
            raise SystemError_(
                f"Kautz zeta must be in (0, 1) for a stable complex pair, got {zeta}"
            )
        N = _positive_int(order, "Kautz order")
        self.wn, self.zeta, self.order = wn, zeta, N
        p = complex(-zeta * wn, wn * math.sqrt(1 - zeta**2))
        super().__init__([p, p.conjugate()] * N, dt=0.0)

    def __repr__(self) -> str:
        return f"Kautz(wn={self.wn:g}, zeta={self.zeta:g}, order={self.order})"


class OrthonormalBasis(Basis):
    """Generalised orthonormal basis functions (Takenaka–Malmquist) from a list of poles.

    Parameters
    ----------
    poles : sequence of complex
        Stable poles (``Re p < 0`` in continuous time, ``|p| < 1`` in discrete time), e.g.
        taken from the plant and the weights. A complex pole must come with its conjugate
        (the pair gives one real second-order section, so every function is real); real
        poles give first-order sections. Repeated poles are allowed.
    repeat : int
        The whole list is used ``repeat`` times (the periodic GOBF of Heuberger et al.).
    dt : float
        0 (continuous) or the sampling period in s.
    """

    def __init__(self, poles: Sequence[complex], repeat: int = 1, dt: float = 0.0):
        R = _positive_int(repeat, "repeat")
        p = np.atleast_1d(np.asarray(poles, dtype=complex)).ravel()
        self.repeat = R
        super().__init__(np.tile(p, R), dt=dt)

    def __repr__(self) -> str:
        return f"OrthonormalBasis(n_poles={self.n_states}, dt={self.dt})"


class FIR(Basis):
    """Discrete-time finite impulse response basis ``1, z^{-1}, …, z^{-order}``.

    Parameters
    ----------
    order : int
        Number of delays ``N ≥ 1``; ``n_functions = N + 1``.
    dt : float
        Sampling period (s), ``> 0``; must equal the plant's.
    """

    def __init__(self, order: int, dt: float):
        N = _positive_int(order, "FIR order")
        if not dt or _check_dt(dt) == 0:
            raise SystemError_("FIR needs a sampling period dt > 0")
        self.order = N
        super().__init__([0.0] * N, dt=dt)

    def __repr__(self) -> str:
        return f"FIR(order={self.order}, dt={self.dt:g})"


class DiscreteLaguerre(Basis):
    """Discrete-time Laguerre functions ``√(1−a²)/(z−a) · ((1−a z)/(z−a))^{k−1}``.

    Parameters
    ----------
    pole : float
        Real pole ``a ∈ (−1, 1)`` in the z-plane (``a = 0`` gives :class:`FIR`).
    order : int
        Number of functions ``N ≥ 1``; ``n_functions = N + 1``.
    dt : float
        Sampling period (s), ``> 0``.
    """

    def __init__(self, pole: float, order: int, dt: float):
        a = float(pole)
        if not (math.isfinite(a) and -1 < a < 1):
            raise SystemError_(
                f"discrete Laguerre pole must be real in (-1, 1) to be stable, got {pole}"
            )
        N = _positive_int(order, "DiscreteLaguerre order")
        if not dt or _check_dt(dt) == 0:
            raise SystemError_("DiscreteLaguerre needs a sampling period dt > 0")
        self.pole, self.order = a, N
        super().__init__([a] * N, dt=dt)

    def __repr__(self) -> str:
        return f"DiscreteLaguerre(pole={self.pole:g}, order={self.order}, dt={self.dt:g})"


# ---------------------------------------------------------------------------------------
# pole sets
# ---------------------------------------------------------------------------------------
def stable_image(poles, dt: float = 0.0, *, margin: float = 1e-6) -> np.ndarray:
    """Poles reflected into the stable region, with a margin from its boundary.

    Continuous: ``p → −|Re p| + j Im p``; a real part within ``margin·|p|`` of the axis
    becomes ``−margin·|p|``. Discrete: the same on the equivalent continuous pole
    ``s = log(z)/dt`` (``z → exp(s' dt)``), so a pole just inside or outside the unit
    circle keeps its equivalent magnitude; ``z = 0`` stays. Poles at ``s = 0`` (``z = 1``)
    have no stable image of their own magnitude and are dropped; so are non-finite ones.
    """
    p = np.atleast_1d(np.asarray(poles, dtype=complex)).ravel()
    p = p[np.isfinite(p)]
    d = _check_dt(dt)
    if d == 0:
        return _reflect(p, margin)
    origin = np.abs(p) == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        sc = np.log(p[~origin]) / d
    keep = np.isfinite(sc)
    img = np.exp(_reflect(sc[keep], margin) * d)
    return np.concatenate([img, p[origin]])


def _reflect(p: np.ndarray, margin: float) -> np.ndarray:
    mag = np.abs(p)
    p = p[mag > 0]
    mag = mag[mag > 0]
    re = np.minimum(-np.abs(p.real), -margin * mag)
    return re + 1j * p.imag


def distinct_poles(poles, rtol: float = 1e-2, dt: float = 0.0) -> np.ndarray:
    """One pole per cluster: a pole within ``rtol·|p|`` of one kept earlier is dropped.

    Discrete poles are compared through their continuous equivalents ``log(z)/dt`` (poles
    near ``z = 1`` of very different time constants are far apart there); ``z = 0`` is
    its own cluster. The result is closed under conjugation when the input is.
    """
    p = np.atleast_1d(np.asarray(poles, dtype=complex)).ravel()
    d = _check_dt(dt)
    with np.errstate(divide="ignore", invalid="ignore"):
        key = p if d == 0 else np.where(p == 0, -np.inf, np.log(p) / d)
    order = np.argsort(-np.abs(p) if d == 0 else np.abs(key), kind="stable")
    kept: list[tuple[complex, complex]] = []
    for q, kq in zip(p[order], key[order], strict=True):
        real = abs(q.imag) <= _REAL_TOL * max(abs(q), 1.0)
        if not real and q.imag < 0:
            continue  # taken with its partner
        q = complex(q.real, 0.0) if real else complex(q)
        if not np.isfinite(kq):
            if any(k[0] == q for k in kept):
                continue
        elif any(np.isfinite(k[1]) and abs(kq - k[1]) <= rtol * max(abs(kq), 1e-300)
                 for k in kept):
            continue
        kept.append((q, complex(kq)))
    out = []
    for q, _ in kept:
        out += [q] if q.imag == 0 else [q, q.conjugate()]
    return np.asarray(out, dtype=complex)


def pole_magnitudes(poles, dt: float = 0.0) -> np.ndarray:
    """Pole magnitudes in rad/s: ``|p|``, or ``|log z|/dt`` in discrete time."""
    p = np.atleast_1d(np.asarray(poles, dtype=complex)).ravel()
    if _check_dt(dt) == 0:
        return np.abs(p)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.abs(np.log(p)) / _check_dt(dt)


def fastest_pole(sys) -> float:
    """Largest pole magnitude of ``sys`` in rad/s (:func:`pole_magnitudes`; 0 without
    poles)."""
    p = poles(sys)
    return float(np.max(pole_magnitudes(p, sample_time(sys)))) if p.size else 0.0


def real_poles_at(magnitudes, dt: float = 0.0) -> np.ndarray:
    """Stable real poles of the given magnitudes (rad/s): ``−ω``, or ``exp(−ω dt)``."""
    w = np.atleast_1d(np.asarray(magnitudes, dtype=float)).ravel()
    if _check_dt(dt) == 0:
        return (-w).astype(complex)
    return np.exp(-w * _check_dt(dt)).astype(complex)


# ---------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------
def _check_dt(dt) -> float:
    if dt is True:
        return 1.0
    if dt is None or dt is False:
        return 0.0
    d = float(dt)
    if not math.isfinite(d) or d < 0:
        raise SystemError_(f"dt must be 0 (continuous) or a positive period, got {dt}")
    return d


def _positive_float(x, name: str) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError) as err:
        raise SystemError_(f"{name} must be a number, got {x!r}") from err
    if not math.isfinite(v) or v <= 0:
        raise SystemError_(
            f"{name} must be finite and > 0 (a stable pole at s = -{name.split()[-1]}), "
            f"got {x!r}"
        )
    return v


def _positive_int(x, name: str) -> int:
    if isinstance(x, bool) or int(x) != x or int(x) < 1:
        raise SystemError_(f"{name} must be an integer >= 1, got {x!r}")
    return int(x)


def _pair_poles(p: np.ndarray) -> list[complex]:
    """One entry per section: real poles as is, each conjugate pair once (Im > 0).

    Order is kept (a pair sits where its first member appears). Raises if a complex pole
    has no conjugate partner.
    """
    scale = np.maximum(np.abs(p), 1.0)
    is_real = np.abs(p.imag) <= _REAL_TOL * scale
    used = np.zeros(p.size, dtype=bool)
    out: list[complex] = []
    for i, q in enumerate(p):
        if used[i]:
            continue
        used[i] = True
        if is_real[i]:
            out.append(complex(q.real, 0.0))
            continue
        cand = [j for j in range(p.size)
                if not used[j] and not is_real[j]
                and abs(p[j] - np.conj(q)) <= 1e-9 * max(abs(q), 1.0)]
        if not cand:
            raise SystemError_(
                f"complex basis pole {q:.6g} has no conjugate partner in the list; give "
                "conjugate pairs so that the basis functions are real"
            )
        used[cand[0]] = True
        out.append(complex(q.real, abs(q.imag)))
    return out


def _inner_section(q: complex, dt: float):
    """Balanced realisation (A, B, C, D) of the inner (all-pass) section of pole q."""
    if dt == 0:
        if q.imag == 0:
            a = -q.real
            r = math.sqrt(2 * a)
            # (s − a)/(s + a):  A + Aᵀ + BBᵀ = 0, C = −D Bᵀ
            return (np.array([[-a]]), np.array([[r]]), np.array([[-r]]), np.array([[1.0]]))
        b = -2 * q.real
        c = abs(q) ** 2
        rb = math.sqrt(2 * b)
        A = np.array([[-b, -math.sqrt(c)], [math.sqrt(c), 0.0]])
        B = np.array([[rb], [0.0]])
        # (s² − b s + c)/(s² + b s + c); states are the two Kautz functions
        return A, B, -B.T, np.array([[1.0]])
    if q.imag == 0:
        a = q.real
        r = math.sqrt(1 - a * a)
        # (1 − a z)/(z − a):  A Aᵀ + BBᵀ = I
        return (np.array([[a]]), np.array([[r]]), np.array([[r]]), np.array([[-a]]))
    # discrete complex pair: the continuous balanced section of the pole
    # p = (q − 1)/(q + 1) mapped by z = (1 + s)/(1 − s) with the √2-scaled realisation,
    # which keeps both Gramians (so the identity) and the all-pass property, and stays
    # accurate for poles next to z = 1 (a Lyapunov solve there is not)
    p = (q - 1) / (q + 1)
    Ac, Bc, Cc, Dc = _inner_section(p, 0.0)
    E = np.eye(2) - Ac
    A = np.linalg.solve(E, np.eye(2) + Ac)
    B = math.sqrt(2.0) * np.linalg.solve(E, Bc)
    C = math.sqrt(2.0) * np.linalg.solve(E.T, Cc.T).T
    D = Dc + Cc @ np.linalg.solve(E, Bc)
    return A, B, C, D


def _section_response(q: complex, dt: float, s: np.ndarray):
    """State responses ``(sI − A_i)^{-1} B_i`` (F, k) and the all-pass value (F,)."""
    if dt == 0:
        if q.imag == 0:
            a = -q.real
            V = (math.sqrt(2 * a) / (s + a))[:, None]
            return V, (s - a) / (s + a)
        b = -2 * q.real
        c = abs(q) ** 2
        d = s * s + b * s + c
        V = np.stack([math.sqrt(2 * b) * s / d, math.sqrt(2 * b * c) / d], axis=1)
        return V, (s * s - b * s + c) / d
    if q.imag == 0:
        a = q.real
        r = math.sqrt(1 - a * a)
        return (r / (s - a))[:, None], (1 - a * s) / (s - a)
    A, B, C, D = _inner_section(q, dt)
    M = s[:, None, None] * np.eye(2)[None] - A[None]
    V = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (s.size, 2, 1)))[:, :, 0]
    G = (V @ C.T)[:, 0] + D[0, 0]
    return V, G


def _cascade(blocks):
    """Series connection section 1 → section 2 → …; states in section order."""
    n = sum(b[0].shape[0] for b in blocks)
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    # running output map of the cascade so far: y = Cy x + Dy u
    Cy = np.zeros((1, n))
    Dy = np.ones((1, 1))
    off = 0
    for Ai, Bi, Ci, Di in blocks:
        k = Ai.shape[0]
        sl = slice(off, off + k)
        A[sl, :] += Bi @ Cy
        A[sl, sl] += Ai
        B[sl] = Bi @ Dy
        Cy = Di @ Cy
        Cy[:, sl] += Ci
        Dy = Di @ Dy
        off += k
    return A, B, Cy, Dy


def step_response_ss(A, B, C, D, dt: float, t) -> np.ndarray:
    """Exact unit-step response ``y(t)`` of ``(A, B, C, D)`` from rest; shape (T, p).

    Continuous time: the state moves between consecutive sample times by the matrix
    exponential of ``[[A, B], [0, 0]]·Δt`` (exact for a constant input). Discrete time:
    ``x[k+1] = A x[k] + B``, sampled at ``t/dt`` (which must be integers ≥ 0).
    """
    D = np.atleast_2d(np.asarray(D, dtype=float))
    n = np.atleast_2d(np.asarray(A, dtype=float)).shape[0] if np.size(A) else 0
    B = np.asarray(B, dtype=float).reshape(n, -1)[:, :1] if n else np.zeros((0, 1))
    return step_responses(A, B, C, D[:, :1], dt, t)[:, :, 0]
