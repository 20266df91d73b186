"""Exact H∞ norm of a linear time-invariant system.

The norm is computed by the Bruinsma–Steinbuch two-step algorithm [BS90]: a lower bound
is raised by evaluating σ̄(G(jω)) at the imaginary eigenvalues of a Hamiltonian matrix
(the frequencies where some singular value equals γ), and the iteration stops when the
Hamiltonian at ``(1 + 2 tol)·γ_lb`` has no imaginary eigenvalue, which *certifies* that no
frequency exceeds it. Each new lower bound is polished by a bounded scalar maximisation of
σ̄ between neighbouring crossing frequencies, so the value returned is an attained value
σ̄(G(jω_peak)) with ``‖G‖∞ ∈ [value, value·(1 + 2 tol)]``.

Discrete-time systems are mapped to continuous time by the norm-preserving bilinear
(Cayley) transform ``z = (1 + s)/(1 - s)``; the peak frequency is mapped back. The map
sends poles next to ``z = −1`` (singular Tustin designs put controller poles within 1e-9
of it) far out, where σ̄ loses its accuracy; the norm of such a system is also computed on
``G(−z)`` (the same norm: ``z → −z`` maps the circle onto itself), which brings them next
to ``z = 1``, and the larger value is reported, with a RuntimeWarning when the two
disagree. A σ̄ evaluation that meets a pole on the axis gives ``inf``.

[BS90] N. A. Bruinsma and M. Steinbuch, "A fast algorithm to compute the H∞-norm of a
transfer function matrix", Systems & Control Letters 14 (1990) 287–293.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.linalg as sla

from .errors import LmiGimcError, OptionError, SystemError_
from .systems import as_statespace, is_continuous, sample_time

__all__ = ["hinf_norm", "hinf_norm_below", "largest_singular_values", "sigma_max"]

_MAX_ITER = 100
_SCREEN_KEEP = 48  # screened candidates evaluated exactly
#: Discrete poles this close to z = −1 map to continuous poles beyond 2/_NEAR_NYQUIST:
#: the norm is then also computed on G(−z) (module docstring).
_NEAR_NYQUIST = 1e-3
#: Relative disagreement of the two orientations that is reported as a warning.
_ORIENTATION_RTOL = 1e-4


def sigma_max(A, B, C, D, omega) -> np.ndarray:
    """Largest singular value of ``C (jωI - A)^{-1} B + D`` at each ω (continuous time)."""
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    n = A.shape[0]
    if n == 0:
        G = np.broadcast_to(D.astype(complex), (len(omega),) + D.shape)
    else:
        M = 1j * omega[:, None, None] * np.eye(n)[None] - A[None]
        X = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (len(omega),) + B.shape))
        G = C[None] @ X + D[None]
    return largest_singular_values(G)


def largest_singular_values(G: np.ndarray) -> np.ndarray:
    """σ̄ of each matrix of a stack ``G`` of shape ``(N, p, m)``.

    A row or column is measured by its 2-norm; a stack with two rows or two columns by
    the closed form ``σ̄² = (a + c)/2 + √(((a − c)/2)² + |b|²)`` of its 2×2 Gram matrix
    ``[[a, b], [b̄, c]]``, each matrix first scaled by its largest entry (every term is
    nonnegative, so the value is accurate to a few ulps, as an SVD's); others (and any
    stack with a non-finite entry) by an SVD.
    """
    G = np.asarray(G)
    N, p, m = G.shape
    if p == 1 or m == 1:
        return np.sqrt(np.sum(np.abs(G) ** 2, axis=(1, 2)))
    if min(p, m) != 2 or not np.isfinite(G).all():
        return np.linalg.svd(G, compute_uv=False)[:, 0]
    if m != 2:
        G = np.swapaxes(G, 1, 2)
    scale = np.max(np.abs(G), axis=(1, 2))
    safe = np.where(scale > 0, scale, 1.0)
    G = G / safe[:, None, None]
    g0, g1 = G[:, :, 0], G[:, :, 1]
    a = np.sum(g0.real**2 + g0.imag**2, axis=1)
    c = np.sum(g1.real**2 + g1.imag**2, axis=1)
    b = np.sum(np.conj(g0) * g1, axis=1)
    h = 0.5 * (a - c)
    return safe * np.sqrt(0.5 * (a + c) + np.sqrt(h * h + (b.real**2 + b.imag**2)))


def _screen(A, B, C, D, omega) -> np.ndarray:
    """σ̄ at many frequencies through one complex Schur form ``A = Z T Zᴴ``: a triangular
    back substitution over the ``n`` rows, vectorised over frequencies and inputs.

    For *screening only*: the Schur similarity spreads rounding of size ``eps·‖A‖`` over
    every entry, which on stiff closed loops is well above that of the batched LU solve
    of :func:`sigma_max` (docs/norms.md); every value a norm reports comes from the
    latter.
    """
    n, m = B.shape
    p = C.shape[0]
    T, Z = sla.schur(A, output="complex", check_finite=False)
    Bt, Ct, d = Z.conj().T @ B, C @ Z, np.diag(T)
    N = omega.size
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.repeat(1.0 / (1j * omega[None, :] - d[:, None]), m, axis=1)  # (n, N·m)
        rhs = np.tile(Bt, (1, N))  # column k·m + j: input j at frequency k
        X = np.empty((n, N * m), dtype=complex)
        X[n - 1] = rhs[n - 1] * inv[n - 1]
        for i in range(n - 2, -1, -1):
            X[i] = (rhs[i] + T[i, i + 1:] @ X[i + 1:]) * inv[i]
        G = (Ct @ X).reshape(p, N, m).transpose(1, 0, 2) + D[None]
    vals = largest_singular_values(G)
    return np.where(np.isfinite(vals), vals, -np.inf)


def _to_continuous(A, B, C, D):
    """Bilinear map z = (1+s)/(1-s): same H∞ norm, unit circle -> imaginary axis."""
    n = A.shape[0]
    E = np.eye(n) + A
    try:
        lu = sla.lu_factor(E)
    except (ValueError, np.linalg.LinAlgError) as err:  # pragma: no cover - A has eig -1
        raise LmiGimcError("discrete system has a pole at z = -1") from err
    EiB = sla.lu_solve(lu, B)
    CEi = sla.lu_solve(lu, C.T, trans=1).T
    Ac = sla.lu_solve(lu, A - np.eye(n))
    return Ac, math.sqrt(2.0) * EiB, math.sqrt(2.0) * CEi, D - C @ EiB


def _refine(fvec, x0: float, f0: float, lo: float, hi: float, *,
            half: float | None = None, points: int = 33,
            rounds: int = 40, ftol: float = 0.0) -> tuple[float, float]:
    """Maximise ``f`` near ``x0`` inside ``[lo, hi]`` by shrinking grids (vectorised).

    ``fvec`` evaluates f on an array. The bracket starts at ``x0 ± half`` (default
    ``1e-4·|x0|``; ``half=inf``: the whole ``[lo, hi]``), clipped to ``[lo, hi]``; each
    round evaluates ``points`` equispaced points and keeps the two intervals around the
    best one (the bracket shrinks 16× per round), until it is below 4 ulps of x0. Returns
    the best point seen (never worse than ``(x0, f0)``). With ``ftol > 0`` it also stops
    once the best point's neighbours lie within ``ftol·best`` of it: f being smooth, the
    maximum inside the bracket is then known to about that relative accuracy.
    """
    if half is None:
        half = max(1e-4 * abs(x0), 1e-12)
    a, b = max(lo, x0 - half), min(hi, x0 + half)
    best_x, best_f = float(x0), float(f0)
    for _ in range(rounds):
        stop = 4 * np.spacing(max(abs(a), abs(b), 1e-300))
        if not (b - a > stop):
            break
        xs = np.linspace(a, b, points)
        fs = fvec(xs)
        k = int(np.argmax(fs))
        if fs[k] > best_f:
            best_x, best_f = float(xs[k]), float(fs[k])
        a, b = xs[max(k - 1, 0)], xs[min(k + 1, points - 1)]
        if ftol > 0 and fs[k] - min(fs[max(k - 1, 0)], fs[min(k + 1, points - 1)]) <= (
                ftol * abs(fs[k])):
            break
    return best_x, best_f


def _imaginary_eigs(A, B, C, D, gamma) -> np.ndarray:
    """Nonnegative ω with jω (numerically) a finite eigenvalue of the extended pencil at γ.

    The frequencies where γ is a singular value of G(jω) are the imaginary eigenvalues s of

        [[A, 0, B, 0], [0, -Aᵀ, 0, -Cᵀ], [C, 0, D, -γI], [0, Bᵀ, -γI, Dᵀ]] - s·diag(I, I, 0, 0)

    (x, adjoint state, input v, output u with G v = γ u, Gᴴ u = γ v). Unlike the
    Hamiltonian it needs no inverse of DᵀD - γ²I, which is nearly singular when γ is
    close to ‖D‖, and its blocks stay the size of the data on ill-conditioned
    realisations (docs/norms.md).
    """
    n = A.shape[0]
    p, m = D.shape
    # exact rescalings that leave the crossing frequencies unchanged: G/γ against 1 and
    # the scalar state scaling that equalises ‖B‖ and ‖C‖ (docs/norms.md)
    nb, nc = float(np.linalg.norm(B)), float(np.linalg.norm(C))
    alpha = math.sqrt(nc / nb) if nb > 0 and nc > 0 else 1.0
    sg = math.sqrt(gamma)
    B, C, D = B * (alpha / sg), C / (alpha * sg), D / gamma
    # columns (x, adjoint state, v, u); rows (x, adjoint state, G v = γ u, Gᴴ u = γ v)
    x, a = slice(0, n), slice(n, 2 * n)
    v, u = slice(2 * n, 2 * n + m), slice(2 * n + m, None)
    out, inp = slice(2 * n, 2 * n + p), slice(2 * n + p, None)
    M = np.zeros((2 * n + m + p, 2 * n + m + p))
    M[x, x], M[x, v] = A, B
    M[a, a], M[a, u] = -A.T, -C.T
    M[out, x], M[out, v], M[out, u] = C, D, -np.eye(p)
    M[inp, a], M[inp, v], M[inp, u] = B.T, -np.eye(m), D.T
    E = np.zeros_like(M)
    E[:2 * n, :2 * n] = np.eye(2 * n)
    with np.errstate(all="ignore"):
        lam = sla.eigvals(M, E)
    lam = lam[np.isfinite(lam)]
    if lam.size == 0:
        return np.zeros(0)
    scale = max(1.0, np.max(np.abs(lam)))
    # loose on purpose: a false candidate costs one σ̄ evaluation, a missed one ends the
    # iteration below the norm; coalescing crossings are placed with errors far above
    # sqrt(eps) on ill-conditioned realisations (docs/norms.md)
    near = np.abs(lam.real) <= 1e-2 * np.maximum(np.abs(lam), 1e-3 * scale)
    w = np.abs(lam[near].imag)
    return np.unique(np.round(w, 14))


def _matrices(ss):
    """``(A, B, C, D)`` of a StateSpace as float arrays with consistent shapes."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (ss.A, ss.B, ss.C, ss.D))
    n = A.shape[0]
    A, B, C = A.reshape(n, n), B.reshape(n, D.shape[1]), C.reshape(D.shape[0], n)
    if not all(np.all(np.isfinite(M)) for M in (A, B, C, D)):
        raise SystemError_("hinf_norm: system matrices contain NaN or inf")
    return A, B, C, D


def _balanced(A, B, C):
    """A diagonal similarity by powers of two (exact) balancing A; the transfer function
    is unchanged."""
    _, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
    return A / scale[:, None] * scale[None, :], B / scale[:, None], C * scale[None, :]


def _start(A, B, C, D, lam, smax) -> tuple[float, float, float, float]:
    """Lower bound ``(σ̄, ω, ω₋, ω₊)`` from ω = 0, ∞, the pole frequencies and a sweep over
    the pole magnitudes (and around each pole), screened through the Schur form; the
    :data:`_SCREEN_KEEP` best screened candidates are evaluated exactly, so the bound is
    an attained value of σ̄; ``ω₋, ω₊`` are the candidates next to ω (where its peak is
    expected; ``2ω + 1`` above the last)."""
    mags = np.abs(lam)
    mags = mags[np.isfinite(mags) & (mags > 0)]
    sweep = (np.logspace(np.log10(mags.min()) - 2, np.log10(mags.max()) + 2, 160)
             if mags.size else np.zeros(0))
    near = (mags[:, None] * np.logspace(-0.5, 0.5, 9)[None, :]).ravel()  # around each pole
    cand = np.concatenate([[0.0], np.abs(lam), np.abs(lam.imag), sweep, near])
    cand = np.unique(cand[np.isfinite(cand)])
    close = np.arange(cand.size)
    if A.shape[0] > 1:
        sv = _screen(A, B, C, D, cand)
        if np.isfinite(np.max(sv)) and cand.size > _SCREEN_KEEP:
            close = np.argsort(sv)[-_SCREEN_KEEP:]  # the screen errs: keep the best few
    vals = smax(cand[close])
    k = int(np.argmax(vals))
    gamma_lb, j = float(vals[k]), int(close[k])
    d_norm = float(np.linalg.norm(D, 2))
    if d_norm >= gamma_lb:
        return d_norm, math.inf, math.inf, math.inf
    hi = float(cand[j + 1]) if j + 1 < cand.size else 2.0 * float(cand[j]) + 1.0
    return gamma_lb, float(cand[j]), float(cand[max(j - 1, 0)]), hi


def _raise_bound(A, B, C, D, smax, gamma_lb: float, w_peak: float, tol: float):
    """One Bruinsma–Steinbuch step: ``(σ̄, ω, certified)`` from the crossings at
    ``(1 + 2 tol)·γ_lb``, polished between the neighbouring crossing frequencies."""
    w = _imaginary_eigs(A, B, C, D, (1.0 + 2.0 * tol) * gamma_lb)
    if w.size == 0:
        return gamma_lb, w_peak, True
    mids = 0.5 * (w[:-1] + w[1:]) if w.size > 1 else np.zeros(0)
    pts = np.concatenate([w, mids])
    vals = smax(pts)
    k = int(np.argmax(vals))
    if vals[k] <= gamma_lb * (1.0 + tol):  # only spurious candidates: certified
        return gamma_lb, w_peak, True
    grid = np.concatenate([[0.0], w, [2.0 * w[-1] + 1.0]])
    x0 = pts[k]
    j = np.searchsorted(grid, x0)
    lo, hi = grid[max(j - 1, 0)], grid[min(j, len(grid) - 1)]
    if hi <= lo:
        lo, hi = 0.5 * x0, 2.0 * x0 + 1.0
    # the whole interval, stopping once flat to 0.1·tol, then the polish around the best
    best_w, best_v = _refine(smax, float(x0), float(vals[k]), lo, hi, half=math.inf,
                             ftol=0.1 * tol)
    best_w, best_v = _refine(smax, best_w, best_v, lo, hi, ftol=0.1 * tol)
    return best_v, best_w, False


def _continuous_norm(A, B, C, D, lam, tol: float) -> tuple[float, float]:
    """``(‖G‖∞, peak ω)`` of a stable continuous realisation with eigenvalues ``lam``."""
    A, B, C = _balanced(A, B, C)  # lam stays valid: a diagonal similarity

    def smax(w):
        return sigma_max(A, B, C, D, w)

    gamma_lb, w_peak, lo, hi = _start(A, B, C, D, lam, smax)
    if gamma_lb == 0.0:
        return 0.0, 0.0
    if math.isfinite(w_peak):
        # the interval between the neighbouring candidates, then the polish around the best
        w_peak, gamma_lb = _refine(smax, w_peak, gamma_lb, lo, hi, half=math.inf,
                                   ftol=0.1 * tol)
        w_peak, gamma_lb = _refine(smax, w_peak, gamma_lb, 0.0, math.inf, ftol=0.1 * tol)
    for _ in range(_MAX_ITER):
        gamma_lb, w_peak, done = _raise_bound(A, B, C, D, smax, gamma_lb, w_peak, tol)
        if done:
            return gamma_lb, w_peak
    raise LmiGimcError(  # pragma: no cover - quadratic convergence makes this unreachable
        f"hinf_norm did not converge in {_MAX_ITER} iterations (last bound {gamma_lb:.6g})")


def hinf_norm(sys, tol: float = 1e-10, *, return_frequency: bool = False):
    """Exact H∞ norm of a stable LTI system.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous- or discrete-time, SISO or MIMO. A proper transfer function is
        converted to state space; an improper one raises :class:`ImproperSystemError`.
    tol : float
        Relative accuracy: the true norm lies in ``[value, value·(1 + 2·tol)]``, up to the
        accuracy of σ̄ evaluations on the realisation given: ~1e-13 on well-conditioned
        ones, ~1e-10 on GIMC closed loops with cond(A) ~ 1e11 (checked against 50-digit
        arithmetic), and no better than ``eps·cond(A)`` in general.
    return_frequency : bool
        Also return the peak frequency in rad/s (``inf`` if the peak is the
        high-frequency limit of a continuous system, ``π/dt`` for discrete Nyquist).

    Returns
    -------
    float, or (float, float) with ``return_frequency``.
        ``inf`` (and frequency ``nan``) if the realisation is not stable (an eigenvalue of
        A with ``Re λ >= 0``, or ``|λ| >= 1`` in discrete time): the H∞ norm of an internally
        unstable closed loop is taken as infinite, which is what verification needs.

    Examples
    --------
    >>> import control as ct
    >>> round(hinf_norm(ct.tf([1], [1, 0.2, 1])), 6)   # 1/(2ζ√(1-ζ²)), ζ = 0.1
    5.025189
    """
    if not (0 < tol < 1):
        raise OptionError(f"tol must be in (0, 1), got {tol}")
    ss = as_statespace(sys, name="sys")
    A, B, C, D = _matrices(ss)
    continuous = is_continuous(ss)
    dt = None if continuous else sample_time(ss)

    def result(value, w_c):
        if not return_frequency:
            return value
        if continuous or not math.isfinite(value):
            return value, w_c
        theta = math.pi if math.isinf(w_c) else 2.0 * math.atan(w_c)
        return value, theta / dt

    if D.size == 0:
        return result(0.0, 0.0)
    if A.shape[0] == 0:
        return result(float(np.linalg.norm(D, 2)), 0.0)
    forms = _continuous_forms(A, B, C, D, continuous)
    if not forms:
        return result(math.inf, math.nan)
    try:
        norms = [_continuous_norm(*f, tol) for f in forms]
    except np.linalg.LinAlgError:  # σ̄ met a pole on the axis: unbounded on this realisation
        return result(math.inf, math.nan)
    return result(*_larger_orientation(norms))


def _continuous_forms(A, B, C, D, continuous: bool) -> list[tuple]:
    """``(A, B, C, D, eigenvalues)`` of the continuous realisations the norm is decided on:
    none if the system is unstable (decided on the realisation as given, as
    :func:`lmi_gimc.systems.is_stable` does); the bilinear equivalent of a discrete one,
    and of ``G(−z)`` (realisation ``(−A, B, −C, D)``, the same norm) too when a pole lies
    within :data:`_NEAR_NYQUIST` of ``z = −1``."""
    lam = np.linalg.eigvals(A)
    if (np.max(lam.real) >= 0) if continuous else (np.max(np.abs(lam)) >= 1):
        return []
    if continuous:
        return [(A, B, C, D, lam)]
    mapped = [_to_continuous(A, B, C, D)]
    if np.min(np.abs(lam + 1.0)) < _NEAR_NYQUIST:
        mapped.append(_to_continuous(-A, B, -C, D))
    return [(*m, np.linalg.eigvals(m[0])) for m in mapped]


def _larger_orientation(norms: list[tuple[float, float]]) -> tuple[float, float]:
    """The larger ``(value, w_c)`` of the forms of :func:`_continuous_forms` (the second's
    frequency ``θ' = π − θ`` is ``w_c' = 1/w_c`` in the bilinear coordinates), with a
    warning when the two orientations disagree."""
    if len(norms) == 1:
        return norms[0]
    (value, w_c), (v2, w2) = norms
    if not math.isclose(v2, value, rel_tol=_ORIENTATION_RTOL):
        warnings.warn(
            f"hinf_norm: a pole within {_NEAR_NYQUIST:g} of z = -1 and the two bilinear "
            f"orientations disagree ({value:.9g} on G(z), {v2:.9g} on G(-z)): the "
            f"realisation is too ill-conditioned for an exact norm; the larger is "
            f"reported", RuntimeWarning, stacklevel=3)
    if v2 > value:
        return v2, (math.inf if w2 == 0 else 1.0 / w2)
    return value, w_c


def hinf_norm_below(sys, gamma: float) -> tuple[bool, float]:
    """Is ``‖sys‖∞ < γ``? One Hamiltonian test, not the norm: ``(holds, attained)``.

    The bound holds when the system is stable, ``σ̄(D) < γ`` and σ̄ stays below γ at ω = 0,
    at every candidate crossing of γ (the near-axis eigenvalues of the pencil of
    :func:`hinf_norm`'s iteration) and midway between neighbouring candidates: a
    frequency band above γ has crossings at both ends, so one of those points lies in
    it. Otherwise ``attained`` is the largest σ̄ found (``inf`` if unstable), an attained
    value and so a lower bound on the norm, at least γ. The test is as sound as the
    certification step of :func:`hinf_norm`, which it shares.
    """
    ss = as_statespace(sys, name="sys")
    A, B, C, D = _matrices(ss)
    gamma = float(gamma)
    if A.shape[0] == 0 or D.size == 0:
        d_norm = float(np.linalg.norm(D, 2)) if D.size else 0.0
        return d_norm < gamma, d_norm
    forms = _continuous_forms(A, B, C, D, is_continuous(ss))
    if not forms:
        return False, math.inf
    top = 0.0
    try:
        for f in forms:  # the bound holds only if it holds on every orientation
            holds, attained = _below(*f, gamma)
            top = max(top, attained)
            if not holds:
                return False, top
    except np.linalg.LinAlgError:  # as in hinf_norm
        return False, math.inf
    return True, top


def _below(A, B, C, D, lam, gamma: float) -> tuple[bool, float]:
    """:func:`hinf_norm_below` on a stable continuous realisation with eigenvalues
    ``lam``: σ̄ at ω = 0, at the crossings of γ and between them, and at the pole
    magnitudes and frequencies."""
    d_norm = float(np.linalg.norm(D, 2))  # σ̄ at ω = ∞ (at Nyquist for discrete time)
    if d_norm >= gamma:
        return False, d_norm
    A, B, C = _balanced(A, B, C)

    def smax(w):
        return sigma_max(A, B, C, D, w)

    w = _imaginary_eigs(A, B, C, D, gamma)
    # also at the pole magnitudes: a peak barely above γ next to ω = 0 on an
    # ill-conditioned loop has crossings that the pencil does not resolve (docs/norms.md)
    poles = np.abs(lam[np.isfinite(lam)])
    pts = np.concatenate([[0.0], w, 0.5 * (w[:-1] + w[1:]), poles, np.abs(lam.imag)])
    top = float(np.max(smax(pts)))
    return (True, top) if top < gamma else (False, top)
