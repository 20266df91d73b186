"""Small helpers over :class:`control.StateSpace`.

Conventions used throughout the library
---------------------------------------
* A *generalized plant* ``P`` maps ``(w, u) -> (z, y)``; its inputs are ordered
  ``[w; u]`` and its outputs ``[z; y]``. ``ncon = dim u`` (last inputs), ``nmeas = dim y``
  (last outputs), exactly as in python-control's ``hinfsyn``/``augw`` and MATLAB.
* A controller ``K`` maps ``y -> u`` with **positive** feedback, ``u = K y``, and the
  closed loop is the lower linear fractional transformation
  ``lft(P, K) = P11 + P12 K (I - P22 K)^{-1} P21`` (python-control's convention).
* Frequencies are in rad/s for continuous-time systems and rad/sample scaled by ``1/dt``
  (i.e. rad/s) for discrete-time systems with a numeric ``dt``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
import scipy.linalg as sla
import scipy.signal as ssig

from .errors import ImproperSystemError, SystemError_

__all__ = [
    "PlantBlocks",
    "as_statespace",
    "is_continuous",
    "partition",
    "lft",
    "frequency_response",
    "poles",
    "analysis_grid",
    "sample_time",
    "is_stable",
    "stability_margin",
    "balance_plant",
    "balance_states",
    "bordered_scaling",
    "balance_io",
    "statespace",
    "ss_matrices",
    "tf_to_statespace",
    "step_responses",
]


def statespace(A, B, C, D, dt=0) -> ct.StateSpace:
    """Build a StateSpace without python-control's automatic state removal.

    python-control keeps the given realisation; empty matrices get consistent shapes.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float)
    C = np.asarray(C, dtype=float)
    D = np.atleast_2d(np.asarray(D, dtype=float))
    n = A.shape[0] if A.size else 0
    p, m = D.shape
    A = A.reshape(n, n)
    B = B.reshape(n, m)
    C = C.reshape(p, n)
    return ct.ss(A, B, C, D, dt)


def ss_matrices(sys: ct.StateSpace) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` as float arrays with consistent shapes (also for 0 states)."""
    n = sys.nstates
    A = np.asarray(sys.A, dtype=float).reshape(n, n)
    B = np.asarray(sys.B, dtype=float).reshape(n, sys.ninputs)
    C = np.asarray(sys.C, dtype=float).reshape(sys.noutputs, n)
    D = np.asarray(sys.D, dtype=float).reshape(sys.noutputs, sys.ninputs)
    return A, B, C, D


def _controllable_basis(A: np.ndarray, B: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Orthonormal basis of the controllable subspace span[B, AB, A²B, ...]."""
    n = A.shape[0]
    basis = np.zeros((n, 0))
    if n == 0:
        return basis
    scale = max(1.0, float(np.linalg.norm(A, 2)), float(np.linalg.norm(B, 2)))
    W = B
    for _ in range(n + 1):
        for _ in range(2):  # re-orthogonalise
            W = W - basis @ (basis.T @ W)
        if W.size == 0:
            break
        U, s, _ = np.linalg.svd(W, full_matrices=False)
        r = int(np.sum(s > tol * scale))
        if r == 0:
            break
        new = U[:, :r]
        basis = np.hstack([basis, new])
        if basis.shape[1] >= n:
            break
        W = A @ new
    return basis


def tf_to_statespace(tf: ct.TransferFunction) -> ct.StateSpace:
    """Minimal realisation of a proper transfer-function matrix without slycot.

    Each nonzero entry is realised by :func:`scipy.signal.tf2ss` (controllable canonical
    form), the blocks are stacked, and a MIMO result is reduced to its controllable and
    observable part with orthonormal Krylov bases. The same realisation results whether
    or not slycot is installed (python-control's own conversion uses slycot when present,
    which would make designs depend on an optional package).
    """
    p, m = tf.noutputs, tf.ninputs
    blocks = []
    D = np.zeros((p, m))
    for i in range(p):
        for j in range(m):
            num = np.trim_zeros(np.atleast_1d(np.asarray(tf.num[i][j], dtype=float)), "f")
            den = np.trim_zeros(np.atleast_1d(np.asarray(tf.den[i][j], dtype=float)), "f")
            if num.size == 0 or not np.any(num):
                continue
            if len(num) > len(den):
                raise ImproperSystemError(
                    f"transfer function entry ({i},{j}) is improper (numerator degree "
                    f"{len(num) - 1} > denominator degree {len(den) - 1})")
            if den.size == 1:
                D[i, j] = num[-1] / den[0]
                continue
            a, b, c, d = ssig.tf2ss(num, den)
            blocks.append((i, j, a, b, c))
            D[i, j] = float(np.squeeze(d))
    n = sum(blk[2].shape[0] for blk in blocks)
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    C = np.zeros((p, n))
    k = 0
    for i, j, a, b, c in blocks:
        r = a.shape[0]
        A[k:k + r, k:k + r] = a
        B[k:k + r, j] = b[:, 0]
        C[i, k:k + r] = c[0, :]
        k += r
    if len(blocks) > 1:
        T = _controllable_basis(A, B)
        A, B, C = T.T @ A @ T, T.T @ B, C @ T
        T = _controllable_basis(A.T, C.T)
        A, B, C = T.T @ A @ T, T.T @ B, C @ T
    if A.size:
        # balance the companion blocks (a power-of-two diagonal similarity, exact)
        _, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
        A = A / scale[:, None] * scale[None, :]
        B = B / scale[:, None]
        C = C * scale[None, :]
    return statespace(A, B, C, D, tf.dt)


def as_statespace(sys, *, name: str = "system") -> ct.StateSpace:
    """Return ``sys`` as a :class:`control.StateSpace`.

    Accepts StateSpace, TransferFunction, or a scalar/array (static gain).
    Raises :class:`ImproperSystemError` for an improper transfer function.
    """
    if isinstance(sys, ct.StateSpace):
        return sys
    if isinstance(sys, ct.TransferFunction):
        try:
            return tf_to_statespace(sys)
        except ImproperSystemError as err:
            raise ImproperSystemError(f"{name}: {err}") from None
    arr = np.atleast_2d(np.asarray(sys, dtype=float))
    return statespace(np.zeros((0, 0)), np.zeros((0, arr.shape[1])),
                      np.zeros((arr.shape[0], 0)), arr)


def is_continuous(sys) -> bool:
    """True for a continuous-time system (``dt == 0``)."""
    return sys.dt is None or sys.dt == 0


@dataclass(frozen=True)
class PlantBlocks:
    """State-space blocks of a generalized plant partitioned as (w, u) -> (z, y)."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    D22: np.ndarray
    dt: float

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def nw(self) -> int:
        return self.B1.shape[1]

    @property
    def nu(self) -> int:
        return self.B2.shape[1]

    @property
    def nz(self) -> int:
        return self.C1.shape[0]

    @property
    def ny(self) -> int:
        return self.C2.shape[0]

    def to_statespace(self) -> ct.StateSpace:
        return statespace(
            self.A,
            np.hstack([self.B1, self.B2]),
            np.vstack([self.C1, self.C2]),
            np.block([[self.D11, self.D12], [self.D21, self.D22]]),
            self.dt,
        )


def partition(P, nmeas: int, ncon: int) -> PlantBlocks:
    """Split a generalized plant into its nine blocks.

    ``nmeas`` is the number of measured outputs y (the last outputs), ``ncon`` the number
    of control inputs u (the last inputs). Raises :class:`SystemError_` on wrong sizes.
    """
    P = as_statespace(P, name="P")
    nmeas, ncon = int(nmeas), int(ncon)
    if nmeas < 1 or ncon < 1:
        raise SystemError_(f"nmeas and ncon must be >= 1, got nmeas={nmeas}, ncon={ncon}")
    if nmeas >= P.noutputs or ncon >= P.ninputs:
        raise SystemError_(
            f"P has {P.noutputs} outputs and {P.ninputs} inputs: nmeas={nmeas}, ncon={ncon} "
            "leave no exogenous input w or no performance output z"
        )
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    nw = P.ninputs - ncon
    nz = P.noutputs - nmeas
    return PlantBlocks(
        A=A,
        B1=B[:, :nw],
        B2=B[:, nw:],
        C1=C[:nz, :],
        C2=C[nz:, :],
        D11=D[:nz, :nw],
        D12=D[:nz, nw:],
        D21=D[nz:, :nw],
        D22=D[nz:, nw:],
        dt=0 if is_continuous(P) else P.dt,
    )


def lft(P, K, nmeas: int | None = None, ncon: int | None = None) -> ct.StateSpace:
    """Lower LFT ``P11 + P12 K (I - P22 K)^{-1} P21`` with positive feedback ``u = K y``.

    ``nmeas``/``ncon`` default to K's inputs/outputs. The realisation keeps the plant states
    first, then the controller states. Raises :class:`SystemError_` if ``I - D22 DK`` is
    singular (ill-posed loop).
    """
    K = as_statespace(K, name="K")
    nmeas = K.ninputs if nmeas is None else nmeas
    ncon = K.noutputs if ncon is None else ncon
    if K.ninputs != nmeas or K.noutputs != ncon:
        raise SystemError_(
            f"K has {K.ninputs} inputs and {K.noutputs} outputs; expected {nmeas} and {ncon}"
        )
    b = partition(P, nmeas, ncon)
    AK, BK, CK, DK = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    nk = AK.shape[0]
    BK = BK.reshape(nk, nmeas)
    CK = CK.reshape(ncon, nk)
    # y = C2 x + D21 w + D22 u,  u = CK xk + DK y  =>  (I - DK D22) u = CK xk + DK C2 x + DK D21 w
    E = np.eye(ncon) - DK @ b.D22
    try:
        Einv = np.linalg.inv(E)
    except np.linalg.LinAlgError as err:
        raise SystemError_("ill-posed feedback loop: I - DK D22 is singular") from err
    if np.linalg.cond(E) > 1e12:
        raise SystemError_("ill-posed feedback loop: I - DK D22 is (nearly) singular")
    # u = Einv (CK xk + DK C2 x + DK D21 w)
    Ux = Einv @ DK @ b.C2
    Uk = Einv @ CK
    Uw = Einv @ DK @ b.D21
    # y = C2 x + D21 w + D22 u
    Yx = b.C2 + b.D22 @ Ux
    Yk = b.D22 @ Uk
    Yw = b.D21 + b.D22 @ Uw
    A = np.block([[b.A + b.B2 @ Ux, b.B2 @ Uk], [BK @ Yx, AK + BK @ Yk]])
    B = np.vstack([b.B1 + b.B2 @ Uw, BK @ Yw])
    C = np.hstack([b.C1 + b.D12 @ Ux, b.D12 @ Uk])
    D = b.D11 + b.D12 @ Uw
    return statespace(A, B, C, D, b.dt)


def frequency_response(sys, omega) -> np.ndarray:
    """Frequency response as an array of shape ``(len(omega), noutputs, ninputs)``.

    ``omega`` in rad/s. For discrete systems ``z = exp(j omega dt)`` (``dt=True`` is taken
    as 1). Computed by batched linear solves, no Python loop over frequencies.
    """
    sys = as_statespace(sys)
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    if is_continuous(sys):
        s = 1j * omega
    else:
        s = np.exp(1j * omega * sample_time(sys))
    if n == 0:
        return np.broadcast_to(D.astype(complex), (len(omega),) + D.shape).copy()
    if n >= SCHUR_MIN_STATES and len(omega) >= 2 * n:
        return _schur_response(A, B, C, D, s)
    return _dense_response(A, B, C, D, s)


def _dense_response(A, B, C, D, s: np.ndarray) -> np.ndarray:
    M = s[:, None, None] * np.eye(A.shape[0])[None] - A[None]
    X = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (s.size,) + B.shape))
    return C[None] @ X + D[None]


#: from this many states (and twice as many frequencies) :func:`frequency_response`
#: evaluates on the complex Schur form: O(n³) once and O(n²) per frequency, against
#: O(n³) per frequency for a batched dense solve
SCHUR_MIN_STATES = 16
#: points closer than this fraction of ‖A‖ to an eigenvalue are evaluated by the dense
#: solve: there the Schur form's eigenvalue error (~eps·‖A‖) is a large part of the gap
SCHUR_NEAR_RTOL = 1e-4


def _schur_response(A, B, C, D, s: np.ndarray) -> np.ndarray:
    """``C (sI − A)⁻¹ B + D`` at the points ``s`` from ``A = U T U*`` (complex Schur, T
    upper triangular): ``(sI − T) Y = U* B`` by back substitution, vectorised over the
    points, then one step of iterative refinement on the residual of ``(sI − A) X = B``
    in the original coordinates. Points within :data:`SCHUR_NEAR_RTOL`·‖A‖ of an
    eigenvalue go to the dense solve (which raises LinAlgError at an eigenvalue)."""
    T, U = sla.schur(A, output="complex")
    gaps = s[:, None] - np.diag(T)[None, :]
    near = np.min(np.abs(gaps), axis=1) < SCHUR_NEAR_RTOL * np.linalg.norm(A, 2)
    out = np.empty((s.size, C.shape[0], B.shape[1]), dtype=complex)
    if np.any(near):
        out[near] = _dense_response(A, B, C, D, s[near])
    far = ~near
    if np.any(far):
        X = _schur_solve(A, B.astype(complex), T, U, s[far], gaps[far])
        out[far] = np.einsum("pn,nfm->fpm", C, X, optimize=True) + D[None]
    return out


def _schur_solve(A, B, T, U, s: np.ndarray, gaps: np.ndarray) -> np.ndarray:
    """``X = (sI − A)⁻¹ B`` at each point, shape ``(n, F, m)``, on the Schur form with one
    refinement step (:func:`_schur_response`)."""
    n, F, m = T.shape[0], s.size, B.shape[1]
    inv_gaps = (1.0 / gaps.T)[:, :, None]          # (n, F, 1)

    def solve(W: np.ndarray) -> np.ndarray:       # (sI − A)⁻¹ W, W and result (n, F, m)
        W = (U.conj().T @ W.reshape(n, F * m)).reshape(n, F, m)
        Y = np.empty_like(W)
        for k in range(n - 1, -1, -1):
            acc = W[k] + (T[k, k + 1:] @ Y[k + 1:].reshape(n - k - 1, F * m)).reshape(F, m)
            Y[k] = acc * inv_gaps[k]
        return (U @ Y.reshape(n, F * m)).reshape(n, F, m)

    Bc = np.broadcast_to(B[:, None, :], (n, F, m))
    X = solve(np.ascontiguousarray(Bc))
    AX = (A @ X.reshape(n, F * m)).reshape(n, F, m)
    return X + solve(Bc - (s[None, :, None] * X - AX))


def analysis_grid(dt: float = 0.0, n: int = 1400) -> np.ndarray:
    """The default analysis frequencies: 1e-3 … 1e4 rad/s, ending below the Nyquist
    frequency ``π/dt`` in discrete time (above it a response repeats itself)."""
    top = 4.0 if not dt else min(4.0, math.log10(0.999 * math.pi / float(dt)))
    return np.logspace(-3, top, n)


def sample_time(sys) -> float:
    """The sample time in seconds: 0 for continuous time, 1 for python-control's
    ``dt=True``."""
    if is_continuous(sys):
        return 0.0
    dt = as_statespace(sys).dt
    return 1.0 if dt is True else float(dt)


def poles(sys) -> np.ndarray:
    """Eigenvalues of the A matrix of the realisation."""
    A = np.asarray(as_statespace(sys).A, dtype=float)
    return np.linalg.eigvals(A) if A.size else np.zeros(0, dtype=complex)


def stability_margin(sys) -> float:
    """Distance of the realisation's eigenvalues into the stable region.

    Continuous: ``-max Re(lambda)``; discrete: ``1 - max |lambda|``. ``inf`` with no states.
    Positive means (internally) stable.
    """
    p = poles(sys)
    if p.size == 0:
        return float("inf")
    if is_continuous(sys):
        return float(-np.max(p.real))
    return float(1.0 - np.max(np.abs(p)))


def is_stable(sys, tol: float = 0.0) -> bool:
    """Internal stability of the realisation: every eigenvalue strictly inside the region.

    ``tol`` demands the margin of :func:`stability_margin` to exceed ``tol``.
    """
    return stability_margin(sys) > tol


def _pow2(x: np.ndarray) -> np.ndarray:
    """Nearest powers of two: scalings by them are exact in floating point."""
    return 2.0 ** np.round(np.log2(x))


def bordered_scaling(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """State scalings balancing the magnitudes ``[[|A|, |B|], [|C|, 0]]``: the state part
    of :func:`scipy.linalg.matrix_balance` (no permutation) on the bordered square."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    M = np.zeros((n + m + p, n + m + p))
    M[:n, :n] = np.abs(A)
    M[:n, n:n + m] = np.abs(B)
    M[n + m:, :n] = np.abs(C)
    _, (sc, _) = sla.matrix_balance(M, permute=False, separate=True)
    return sc[:n].astype(float)


def balance_states(b: PlantBlocks) -> tuple[PlantBlocks, np.ndarray]:
    """Diagonal state similarity ``x = diag(t) x̃`` balancing ``[[|A|, |B|], [|C|, 0]]``.

    :func:`scipy.linalg.matrix_balance` (no permutation) on the magnitudes of the system
    matrix bordered to a square; the scalings are rounded to powers of two (exact) and
    centred so their geometric mean is 1. The transfer behaviour is unchanged. Returns the
    balanced blocks and ``t``.
    """
    n = b.n
    if n == 0:
        return b, np.ones(0)
    t = bordered_scaling(b.A, np.hstack([b.B1, b.B2]), np.vstack([b.C1, b.C2]))
    t = _pow2(t / np.sqrt(float(np.max(t)) * float(np.min(t))))
    ti = 1.0 / t
    return PlantBlocks(b.A * ti[:, None] * t[None, :], b.B1 * ti[:, None], b.B2 * ti[:, None],
                       b.C1 * t[None, :], b.C2 * t[None, :], b.D11, b.D12, b.D21, b.D22,
                       b.dt), t


def balance_io(b: PlantBlocks) -> tuple[PlantBlocks, np.ndarray, np.ndarray]:
    """Power-of-two scalings ``u = diag(su) ũ``, ``ỹ = diag(sy) y`` giving the columns of
    ``[B2; D12]`` and the rows of ``[C2, D21]`` unit norm. The H∞ problem in (w, z) is
    unchanged; a controller ``K̃`` of the scaled plant maps back as
    ``K = diag(su) K̃ diag(sy)``."""

    def colscale(*blocks):
        nrm = np.sqrt(sum(np.sum(blk**2, axis=0) for blk in blocks))
        nrm[nrm == 0] = 1.0
        return _pow2(1.0 / nrm)

    su = colscale(b.B2, b.D12)
    sy = colscale(b.C2.T, b.D21.T)
    return PlantBlocks(b.A, b.B1, b.B2 * su[None, :], b.C1, sy[:, None] * b.C2, b.D11,
                       b.D12 * su[None, :], sy[:, None] * b.D21,
                       (sy[:, None] * b.D22) * su[None, :], b.dt), su, sy


def balance_plant(P, nmeas: int, ncon: int):
    """Scale a generalized plant for numerics; return the scaled plant and the scalings.

    States by :func:`balance_states`, controls and measurements by :func:`balance_io`.
    Returns ``(P_scaled, Su, Sy)`` with diagonal matrices, ``K = Su K̃ Sy``.
    """
    b, _ = balance_states(partition(P, nmeas, ncon))
    b, su, sy = balance_io(b)
    return b.to_statespace(), np.diag(su), np.diag(sy)


_BLOCK = 64  # samples advanced per vectorised block of the step-response recurrence


def _recurrence(Phi: np.ndarray, G: np.ndarray, x0: np.ndarray, count: int) -> np.ndarray:
    """``x[0] = x0``, ``x[k+1] = Phi x[k] + G`` for ``k < count − 1``; array (count, n, m).

    Advanced ``_BLOCK`` samples at a time: ``x[q+j] = Phi^j x[q] + z[j]`` with ``z`` the
    response from rest, so the Python loop runs ``count / _BLOCK`` times instead of
    ``count`` (about 5× faster at 2000 samples; the same floating-point operations up to
    the order of summation).
    """
    n, m = G.shape
    L = max(1, min(_BLOCK, count - 1))
    P = np.empty((L + 1, n, n))
    Z = np.empty((L + 1, n, m))
    P[0], Z[0] = np.eye(n), 0.0
    for j in range(L):
        P[j + 1] = Phi @ P[j]
        Z[j + 1] = Phi @ Z[j] + G
    X = np.empty((count, n, m))
    X[0] = x0
    q = 0
    while q < count - 1:
        k = min(L, count - 1 - q)
        X[q + 1:q + k + 1] = P[1:k + 1] @ X[q] + Z[1:k + 1]
        q += k
    return X


def step_responses(A, B, C, D, dt, t) -> np.ndarray:
    """Exact unit-step responses of every input of ``(A, B, C, D)`` from rest.

    Returns an array of shape ``(len(t), p, m)``: entry ``[i, :, j]`` is the output at
    time ``t[i]`` for a unit step applied to input ``j`` at time 0. Continuous time
    (``dt == 0``): the state moves between sample times by the matrix exponential of
    ``[[A, B], [0, 0]]·h``, exact for a constant input (one exponential for a uniform
    grid, one per distinct spacing otherwise). Discrete time: ``x[k+1] = A x[k] + B``,
    sampled at ``t/dt`` (integers ≥ 0). ``t`` must be finite, ≥ 0 and nondecreasing.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float)).ravel()
    if t.size == 0 or not np.all(np.isfinite(t)) or np.any(t < 0):
        raise SystemError_("step response times must be finite, >= 0 and not empty")
    if np.any(np.diff(t) < 0):
        raise SystemError_("step response times must be nondecreasing")
    D = np.atleast_2d(np.asarray(D, dtype=float))
    p, m = D.shape
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0] if A.size else 0
    if n == 0:
        return np.broadcast_to(D, (t.size, p, m)).copy()
    B = np.asarray(B, dtype=float).reshape(n, m)
    C = np.asarray(C, dtype=float).reshape(p, n)
    if dt:
        k = t / dt
        ki = np.round(k).astype(int)
        if np.any(np.abs(k - ki) > 1e-9 * np.maximum(1.0, k)):
            raise SystemError_("discrete-time step response: times must be multiples of dt")
        X = _recurrence(A, B, np.zeros((n, m)), int(ki.max()) + 1)[ki]
    else:
        M = np.zeros((n + m, n + m))
        M[:n, :n], M[:n, n:] = A, B

        def flow(h: float) -> tuple[np.ndarray, np.ndarray]:
            E = sla.expm(M * h)
            return E[:n, :n], E[:n, n:]

        x0 = np.zeros((n, m))
        if t[0] > 0:
            x0 = flow(t[0])[1]
        d = np.diff(t)
        h = (t[-1] - t[0]) / d.size if d.size else 0.0
        # uniform when every time is within 1e-12·t[-1] of t[0] + k·h (relative, no
        # absolute floor: a picosecond grid is not uniform by accident)
        if d.size == 0 or np.max(np.abs(t - (t[0] + h * np.arange(t.size)))) <= 1e-12 * t[-1]:
            if h > 0:
                X = _recurrence(*flow(h), x0, t.size)
            else:
                X = np.broadcast_to(x0, (t.size, n, m)).copy()
        else:
            X = np.empty((t.size, n, m))
            X[0] = x0
            cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
            for i, h in enumerate(d, start=1):
                if h > 0:
                    key = round(float(h), 12)
                    if key not in cache:
                        cache[key] = flow(float(h))
                    Phi, G = cache[key]
                    X[i] = Phi @ X[i - 1] + G
                else:
                    X[i] = X[i - 1]
    return C @ X + D
