"""Generalized plants: the weighted mixed-sensitivity plant and the GIMC Q-design plant.

Partition convention (see :mod:`lmi_gimc.systems`): inputs ``[w; u]``, outputs ``[z; y]``,
controller ``u = K y`` with positive feedback, closed loop ``lft(P, K)``.

GIMC sign convention
--------------------
The GIMC controller of Zhou & Ren with ``Ũ = K0, Ṽ = I`` and, for a stable ``G_N``,
``Ñ = G_N, M̃ = I`` (an unstable ``G_N`` has the coprime factors of
:mod:`lmi_gimc.coprime`) is implemented as

    u = K0·(r − y) − Q·f,        f = y − G_N·u        (residual of the internal model)

so that the equivalent one-degree-of-freedom controller is
``K = (I − Q G_N)^{-1} (K0 + Q)`` (the paper's eq. (2)). With an output disturbance
``d`` (``y = G u + d``) this gives the paper's eqs. (6)–(7):

    T_yr = K0 G / (1 + K0 G + (G − G_N) Q),    T_yd = (1 − G_N Q) / (1 + K0 G + (G − G_N) Q)

and at the nominal plant ``T_yd = S0 (1 − G_N Q)`` with ``S0 = 1/(1 + K0 G_N)``.
The complementary sensitivity seen by a multiplicative uncertainty ``G = G_N (1 + Δ)`` is
``T = S0 G_N (K0 + Q)``. (The paper's eq. (9) prints ``K0 − Q``, which belongs to the
opposite sign of Q and contradicts its eqs. (6)–(7); we follow (6)–(7).)

The Q-design plants below have the inner control ``v`` entering as ``u = K0 e + v``; the
H∞ controller ``v = K f`` therefore gives ``Q = −K`` (see :func:`q_from_controller`).
"""

from __future__ import annotations

import control as ct
import numpy as np

from .coprime import k0_injection, left_coprime
from .errors import SystemError_
from .systems import as_statespace, is_stable, ss_matrices, statespace

__all__ = [
    "mixed_sensitivity_plant",
    "gimc_plant",
    "q_from_controller",
    "controller_from_q",
    "GIMC_FORMS",
]

GIMC_FORMS = ("open", "closed")


def _weight(W, size: int, name: str) -> ct.StateSpace | None:
    """A weight as a size×size StateSpace; a SISO weight is repeated on the diagonal."""
    if W is None:
        return None
    Ws = as_statespace(W, name=name)
    if Ws.ninputs == 0 or Ws.noutputs == 0:
        return None
    if Ws.ninputs == 1 and Ws.noutputs == 1 and size > 1:
        Ws = ct.append(*([Ws] * size))
    if Ws.ninputs != size or Ws.noutputs != size:
        raise SystemError_(
            f"{name} is {Ws.noutputs}x{Ws.ninputs}; expected SISO or {size}x{size}"
        )
    return Ws



def _weights(W1, W2, W3, ny: int, nu: int, caller: str):
    """W1 (ny×ny), W2 (nu×nu), W3 (ny×ny) as StateSpace or None; at least one given."""
    out = _weight(W1, ny, "W1"), _weight(W2, nu, "W2"), _weight(W3, ny, "W3")
    if all(w is None for w in out):
        raise SystemError_(f"{caller} needs at least one of W1, W2, W3")
    return out


def _weighted_plant(core, W1, W2, W3, ny: int, nu: int, dt) -> ct.StateSpace:
    """Append weights to a core system.

    ``core`` has inputs ``[w (ny); u (nu)]`` and outputs ``[e (ny); u_act (nu);
    t (ny); y (ny)]``, where ``e`` feeds W1, ``u_act`` feeds W2, ``t`` feeds W3 and ``y`` is
    the measurement. Weights that are None are left out (their z rows disappear).
    Realisation: core states, then W1, W2, W3 states; no state is duplicated.
    """
    Ac, Bc, Cc, Dc = core
    nc = Ac.shape[0]
    rows = {"e": slice(0, ny), "u": slice(ny, ny + nu), "t": slice(ny + nu, 2 * ny + nu),
            "y": slice(2 * ny + nu, 3 * ny + nu)}
    C_rows = []
    D_rows = []
    states = []
    for W, sig in ((W1, "e"), (W2, "u"), (W3, "t")):
        if W is None:
            continue
        Aw, Bw, Cw, Dw = ss_matrices(W)
        states.append((Aw, Bw, Cw, Dw, sig))
    n_w = sum(s[0].shape[0] for s in states)
    n_tot = nc + n_w
    A = np.zeros((n_tot, n_tot))
    B = np.zeros((n_tot, ny + nu))
    A[:nc, :nc] = Ac
    B[:nc] = Bc
    off = nc
    for Aw, Bw, Cw, Dw, sig in states:
        k = Aw.shape[0]
        r = rows[sig]
        A[off:off + k, off:off + k] = Aw
        A[off:off + k, :nc] = Bw @ Cc[r]
        B[off:off + k] = Bw @ Dc[r]
        C = np.zeros((Cw.shape[0], n_tot))
        C[:, off:off + k] = Cw
        C[:, :nc] = Dw @ Cc[r]
        C_rows.append(C)
        D_rows.append(Dw @ Dc[r])
        off += k
    Cy = np.zeros((ny, n_tot))
    Cy[:, :nc] = Cc[rows["y"]]
    C_rows.append(Cy)
    D_rows.append(Dc[rows["y"]])
    return statespace(A, B, np.vstack(C_rows), np.vstack(D_rows), dt)


def mixed_sensitivity_plant(G, W1=None, W2=None, W3=None) -> ct.StateSpace:
    """Weighted mixed-sensitivity generalized plant, as MATLAB/python-control ``augw``.

    ::

        [z1]   [W1  -W1 G]
        [z2] = [ 0   W2  ] [w]        y = e = w - G u,   controller u = K y
        [z3]   [ 0   W3 G] [u]
        [ y]   [ I   -G  ]

    so that ``lft(P, K) = [W1 S; W2 K S; W3 T]`` with ``S = (I + G K)^{-1}``, ``T = G K S``.

    Parameters
    ----------
    G : plant, ny×nu (StateSpace or TransferFunction), proper.
    W1, W2, W3 : weights on S (ny×ny), KS (nu×nu) and T (ny×ny); each optional
        (None or an empty system leaves its rows out). A SISO weight on a MIMO plant is
        repeated on the diagonal.

    Returns
    -------
    control.StateSpace with inputs ``[w (ny); u (nu)]`` and outputs
    ``[z1; z2; z3; y (ny)]``; use ``nmeas = ny``, ``ncon = nu``. The realisation has the
    states of G once, then those of W1, W2, W3 (minimal when each piece is).
    """
    Gs = as_statespace(G, name="G")
    ny, nu, dt = Gs.noutputs, Gs.ninputs, Gs.dt
    W1s, W2s, W3s = _weights(W1, W2, W3, ny, nu, "mixed_sensitivity_plant")
    Ag, Bg, Cg, Dg = ss_matrices(Gs)
    ng = Ag.shape[0]
    # core: inputs [w; u], outputs [e; u; t; y] with e = w - G u, t = G u, y = e
    Iy = np.eye(ny)
    Bc = np.hstack([np.zeros((ng, ny)), Bg])
    Cc = np.vstack([-Cg, np.zeros((nu, ng)), Cg, -Cg])
    Dc = np.vstack([
        np.hstack([Iy, -Dg]),
        np.hstack([np.zeros((nu, ny)), np.eye(nu)]),
        np.hstack([np.zeros((ny, ny)), Dg]),
        np.hstack([Iy, -Dg]),
    ])
    return _weighted_plant((Ag, Bc, Cc, Dc), W1s, W2s, W3s, ny, nu, dt)


def gimc_plant(G_N, K0=None, W1=None, W2=None, W3=None, *, form: str = "open",
               k0_coprime: bool = False) -> ct.StateSpace:
    """Generalized plant for the design of the GIMC Youla parameter Q.

    Inputs ``[d (ny); v (nu)]``: output disturbance ``d`` and the inner control ``v``
    (``u = K0 e + v``). Outputs ``[z1; z2; z3; f (ny)]`` with the measured residual
    ``f = y − G_N u``, which at the nominal plant equals ``d`` whatever ``v`` is: the
    model-matching structure (``P22 = 0``) that makes every map affine in Q. For an
    unstable ``G_N`` the residual is ``f = M̃ y − Ñ u = M̃ d`` of the left coprime factors
    of :mod:`lmi_gimc.coprime` (below, a stable ``G_N`` has ``M̃ = I``, ``Ñ = G_N``).

    ``form="open"`` (default, the paper's Section 3): the outer loop is left open, so

        z1 = W1 (1 − G_N Q) d,   z2 = −W2 Q d,   z3 = W3 G_N Q d

    and Q is designed independently of K0 (the separation GIMC is built for); the real
    disturbance map is then ``S0 (1 − G_N Q)``, the product of the outer and inner
    rejection (the source paper's formulation). For an unstable ``G_N`` the open form is
    that of ``Ñ``: ``z1 = W1 (I − Ñ Q) d``, ``z3 = W3 Ñ Q d``, and the real disturbance map
    ``S0 M̃^{-1} (I − Ñ Q) M̃`` (SISO: ``S0 (1 − Ñ Q)``).

    ``form="closed"``: K0 closed, the weights act on the true closed-loop maps of the
    GIMC loop at the nominal plant,

        z1 = W1 S d,   z2 = W2 K S d,   z3 = W3 T d,
        S = S0 (1 − G_N Q),  K S = S0 (K0 + Q),  T = S0 G_N (K0 + Q),
        (for an unstable G_N with ``Q M̃`` in place of ``Q``),

    i.e. the mixed-sensitivity problem of the whole loop restricted to GIMC controllers.
    Its W3 term is the exact robust-stability map for multiplicative uncertainty.

    In both forms the controller ``v = K f`` of ``lft(P, K)`` gives ``Q = −K``, and since
    ``P22 = 0`` internal stability of the design is stability of Q (P itself is stable).
    With K0 the closed form ranges over every stabilising controller that keeps K0's
    structure: ``T_yd = S0 − S0 G_N Q M̃`` where ``S0 G_N`` vanishes at K0's unstable poles
    (integral action stays); for a stable K0 it is every stabilising controller.

    ``k0_coprime=True`` (closed form only) implements K0 from its normalised left coprime
    factors, ``Ṽ u = Ũ e + v`` (:func:`lmi_gimc.coprime.k0_injection`): then Q ranges over
    every stabilising controller also for a K0 with unstable poles (Q may remove its
    integral action).

    For ``form="closed"`` with an unstable G_N, K0 must stabilise G_N.
    """
    if form not in GIMC_FORMS:
        raise SystemError_(f"form must be one of {GIMC_FORMS}, got {form!r}")
    factors = left_coprime(G_N)
    unstable = bool(factors.L.any())
    if unstable and form == "closed" and K0 is None:
        raise SystemError_("G_N is unstable: the closed form needs the K0 that stabilises it")
    # the open form designs on Ñ (= G_N when G_N is stable)
    Gs = factors.N if form == "open" else as_statespace(G_N, name="G_N")
    ny, nu, dt = Gs.noutputs, Gs.ninputs, Gs.dt
    W1s, W2s, W3s = _weights(W1, W2, W3, ny, nu, "gimc_plant")
    Ks = as_statespace(K0, name="K0") if form == "closed" and K0 is not None else None
    if k0_coprime and Ks is None:
        raise SystemError_("k0_coprime: K0 from its coprime factors needs form='closed' "
                           "and a K0 (the open form designs Q without K0)")
    A, B, Cc, Dc = _nominal_loop(Gs, Ks, k0_injection(Ks) if k0_coprime else None)
    if form == "closed" and unstable:
        if not is_stable(statespace(A, B, Cc, Dc, dt)):
            raise SystemError_("K0 does not stabilise G_N (the closed-form loop is unstable)")
        A, B, Cc, Dc = _measure_residual((A, B, Cc, Dc), factors, nu)
    return _weighted_plant((A, B, Cc, Dc), W1s, W2s, W3s, ny, nu, dt)


def _nominal_loop(Gs, Ks, k0=None):
    """The loop ``y = G u + d``, ``u = −K0 y + v`` (``Ks`` None: the loop open), inputs
    ``[d; v]``, outputs ``[y; u; d − y; f = d]``: ``(A, B, C, D)``. ``k0 = (U_v, X_v)``
    of :func:`lmi_gimc.coprime.k0_injection`: ``v`` enters ``u`` through ``U_v`` and K0's
    state through ``X_v``."""
    Ag, Bg, Cg, Dg = ss_matrices(Gs)
    ng = Ag.shape[0]
    ny, nu = Gs.noutputs, Gs.ninputs
    if Ks is not None:
        if Ks.ninputs != ny or Ks.noutputs != nu:
            raise SystemError_(f"K0 is {Ks.noutputs}x{Ks.ninputs}; expected {nu}x{ny}")
        Ak, Bk, Ck, Dk = ss_matrices(Ks)
    else:
        Ak, Bk, Ck, Dk = (np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((nu, 0)),
                          np.zeros((nu, ny)))
    nk = Ak.shape[0]
    # Loop at the nominal plant with r = 0:  y = G_N u + d,  u = -K0 y + v.
    # Solve the algebraic part: u = -Dk (Cg xg + Dg u + d) - Ck xk ... + v
    E = np.eye(nu) + Dk @ Dg
    if np.linalg.cond(E) > 1e12:
        raise SystemError_("ill-posed outer loop: I + DK0 DG is singular")
    Ei = np.linalg.inv(E)
    # u = Ei (-Dk Cg xg + Ck xk - Dk d + v)  (K0 state xk driven by e = -y)
    Ux = np.hstack([-Ei @ Dk @ Cg, Ei @ Ck])
    Ud = -Ei @ Dk
    Uv = Ei if k0 is None else Ei @ k0[0]
    # y = Cg xg + Dg u + d
    Yx = np.hstack([Cg, np.zeros((ny, nk))]) + Dg @ Ux
    Yd = np.eye(ny) + Dg @ Ud
    Yv = Dg @ Uv
    A = np.block([[Ag, np.zeros((ng, nk))], [np.zeros((nk, ng)), Ak]])
    A = A + np.vstack([Bg @ Ux, -Bk @ Yx])
    B = np.vstack([np.hstack([Bg @ Ud, Bg @ Uv]), np.hstack([-Bk @ Yd, -Bk @ Yv])])
    if k0 is not None:
        B[ng:, Yd.shape[1]:] += k0[1]
    n = ng + nk
    # core outputs: e -> W1 gets y (S d), u -> W2 gets u (-(K S) d sign irrelevant),
    # t -> W3 gets d - y (T d), measurement f = d.
    Cc = np.vstack([Yx, Ux, -Yx, np.zeros((ny, n))])
    Dc = np.vstack([
        np.hstack([Yd, Yv]),
        np.hstack([Ud, Uv]),
        np.hstack([np.eye(ny) - Yd, -Yv]),
        np.hstack([np.eye(ny), np.zeros((ny, nu))]),
    ])
    return A, B, Cc, Dc


def _measure_residual(core, factors, nu: int):
    """The core loop with the measurement ``f = M̃ d`` (the observer error states
    ``e' = (A + L C) e + L d``, ``f = H (C e + d)``) in place of ``f = d``."""
    A, B, Cc, Dc = core
    Am, Bm, Cm, Dm = ss_matrices(factors.M)
    n, ne, ny = A.shape[0], Am.shape[0], Cm.shape[0]
    A = np.block([[A, np.zeros((n, ne))], [np.zeros((ne, n)), Am]])
    B = np.vstack([B, np.hstack([Bm, np.zeros((ne, nu))])])
    Ce = np.zeros((Cc.shape[0], ne))
    Ce[-ny:] = Cm
    Dc = Dc.copy()
    Dc[-ny:, :ny] = Dm
    return A, B, np.hstack([Cc, Ce]), Dc


def q_from_controller(K) -> ct.StateSpace:
    """Youla parameter Q of GIMC from the controller ``v = K f`` of :func:`gimc_plant`."""
    return -as_statespace(K, name="K")


def controller_from_q(Q) -> ct.StateSpace:
    """Inverse of :func:`q_from_controller`."""
    return -as_statespace(Q, name="Q")
