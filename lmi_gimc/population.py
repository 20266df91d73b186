"""Seeded random populations of the H∞ problems engineers pose, for cross-checks.

Every numerical claim of the library (accuracy, "never fails", speed) is checked on draws
from :func:`draw_problem`, not only on the shipped problem files. A draw is an S/KS/T
mixed-sensitivity problem (:func:`lmi_gimc.mixed_sensitivity_plant`, as ``augw``):

* plant ``G``: SISO (55 %), 2×2 (35 %) or 3×3 (10 %), of order 1–5; stable, with one
  unstable real pole, or non-minimum-phase (a right-half-plane zero); strictly proper,
  or biproper (``D22 ≠ 0``) in 15 % of draws;
* ``W1 = (s/M + ωB)/(s + ωB·A)`` per channel (the textbook performance weight),
  ``M`` in 1.2–2.5, ``ωB`` log-uniform in 0.01–30 rad/s, ``A`` in {1e-4, 1e-3, 1e-2};
* ``W2`` a constant log-uniform in 0.01–1 (70 %), a high-pass ``c (s + ωc)/(ε s + ωc)``
  (15 %), a tiny constant 1e-5–1e-3 (near-singular, 5 %) or absent (singular when ``G``
  is strictly proper, 10 %);
* ``W3`` absent (50 %) or the high-pass ``(s + ωT/2)/(0.01 s + ωT)`` per channel;
* continuous (70 %), or the generalized plant discretised by ZOH (15 %) or Tustin (15 %)
  with ``dt = min(0.01, 0.2/|fastest pole|)``.

The generalized plants have 3–14 states. A draw depends only on its seed, so a failing
draw is reproduced by ``draw_problem(seed)``.

Examples
--------
>>> from lmi_gimc.population import draw_problem
>>> p = draw_problem(7)
>>> p.plant.nstates >= 3 and p.nmeas == p.ncon
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from .assumptions import failed_assumptions
from .bilinear import bilinear_to_continuous, tustin_alpha
from .formulation import mixed_sensitivity_plant
from .systems import ss_matrices, statespace

__all__ = ["RandomProblem", "draw_problem", "draw_population", "MAX_STATES"]

#: largest generalized plant a draw produces
MAX_STATES = 14


@dataclass(frozen=True)
class RandomProblem:
    """One draw: the generalized plant and what it is made of.

    ``features`` names the draw's choices (``size``, ``plant``, ``W2``, ``W3``, ``time``,
    ``biproper``); ``regular`` says whether the Riccati method's assumptions hold (on
    the bilinear continuous equivalent for a discrete plant).
    """

    seed: int
    plant: ct.StateSpace
    nmeas: int
    ncon: int
    features: dict
    regular: bool

    @property
    def name(self) -> str:
        f = self.features
        return (f"s{self.seed}-{f['size']}x{f['size']}-{f['plant']}-W2{f['W2']}"
                f"-W3{f['W3']}-{f['time']}")


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _stable_poles(rng: np.random.Generator, order: int) -> list[complex]:
    """Stable poles: real or lightly/well damped pairs, magnitudes 0.05–50 rad/s."""
    poles: list[complex] = []
    while len(poles) < order:
        w = _log_uniform(rng, 0.05, 50.0)
        if order - len(poles) >= 2 and rng.random() < 0.4:
            zeta = rng.uniform(0.1, 0.9)
            re, im = -zeta * w, w * math.sqrt(1 - zeta**2)
            poles += [complex(re, im), complex(re, -im)]
        else:
            poles.append(complex(-w, 0.0))
    return poles


def _real_block(poles: list[complex]) -> np.ndarray:
    """Real block-diagonal matrix with the given (conjugate-closed) spectrum."""
    blocks = []
    for p in poles:
        if p.imag > 0:
            blocks.append(np.array([[p.real, p.imag], [-p.imag, p.real]]))
        elif p.imag == 0:
            blocks.append(np.array([[p.real]]))
    n = len(poles)
    A = np.zeros((n, n))
    k = 0
    for b in blocks:
        m = b.shape[0]
        A[k:k + m, k:k + m] = b
        k += m
    return A


def _siso_plant(rng: np.random.Generator, order: int, kind: str, biproper: bool):
    poles = _stable_poles(rng, order)
    if kind == "unstable":
        poles[-1] = complex(_log_uniform(rng, 0.1, 5.0), 0.0)
        if poles[-2:-1] and poles[-2].imag != 0:  # keep conjugate pairs whole
            poles[-2] = complex(-abs(poles[-2].real), 0.0)
    den = np.real(np.poly(poles))
    nzeros = order if biproper else int(rng.integers(0, order))
    zeros = [complex(-_log_uniform(rng, 0.1, 20.0), 0.0) for _ in range(nzeros)]
    if kind == "nmp":
        if not zeros:
            zeros = [complex(0.0, 0.0)]
        zeros[0] = complex(_log_uniform(rng, 0.2, 20.0), 0.0)
    num = np.real(np.poly(zeros)) if zeros else np.ones(1)
    gain = _log_uniform(rng, 0.2, 5.0) * abs(den[-1]) / max(abs(num[-1]), 1e-12)
    return ct.tf(gain * num, den)


def _mimo_plant(rng: np.random.Generator, size: int, order: int, kind: str,
                biproper: bool):
    for _ in range(100):
        poles = _stable_poles(rng, order)
        if kind == "unstable":
            poles = [p for p in poles if p.imag == 0][:-1] + [p for p in poles if p.imag != 0]
            poles = poles[:order - 1] + [complex(_log_uniform(rng, 0.1, 5.0), 0.0)]
        A = _real_block(poles)
        scale = np.sqrt(np.maximum(np.abs(np.diag(A)), 0.05))[:, None]
        B = rng.standard_normal((order, size)) * scale
        C = rng.standard_normal((size, order)) * scale.T
        D = rng.standard_normal((size, size)) * 0.5 if biproper else np.zeros((size, size))
        G = statespace(A, B, C, D)
        z = ct.zeros(G) if order > 0 else np.array([])
        has_rhp_zero = bool(np.any(np.real(z) > 1e-6))
        if kind == "nmp" and not has_rhp_zero:
            continue
        if kind != "nmp" and has_rhp_zero:
            continue
        return G
    return G


def _w1(rng: np.random.Generator, size: int):
    ws = []
    for _ in range(size):
        M = rng.uniform(1.2, 2.5)
        wb = _log_uniform(rng, 0.01, 30.0)
        A = float(rng.choice([1e-4, 1e-3, 1e-2]))
        ws.append(ct.tf([1.0 / M, wb], [1.0, wb * A]))
    return ws, wb


def _diag(tfs):
    return tfs[0] if len(tfs) == 1 else ct.append(*[ct.ss(t) for t in tfs])


def _w2(rng: np.random.Generator, size: int):
    u = rng.random()
    if u < 0.70:
        return "const", ct.tf([_log_uniform(rng, 0.01, 1.0)], [1.0])
    if u < 0.85:
        c, wc = _log_uniform(rng, 0.01, 1.0), _log_uniform(rng, 0.1, 100.0)
        eps = float(rng.choice([0.1, 0.01]))
        return "highpass", _diag([ct.tf([c, c * wc], [eps, wc])] * size)
    if u < 0.90:
        return "tiny", ct.tf([_log_uniform(rng, 1e-5, 1e-3)], [1.0])
    return "none", None


def _w3(rng: np.random.Generator, size: int, wb: float):
    if rng.random() < 0.5:
        return "none", None
    ws = []
    for _ in range(size):
        wt = min(_log_uniform(rng, 1.0, 100.0) * wb, 1e3)
        ws.append(ct.tf([1.0, wt / 2], [0.01, wt]))
    return "highpass", _diag(ws)


def _discretise(rng: np.random.Generator, P: ct.StateSpace):
    u = rng.random()
    if u < 0.70:
        return "ct", P
    A = ss_matrices(P)[0]
    fastest = float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 1.0
    dt = min(0.01, 0.2 / max(fastest, 1e-12))
    method = "zoh" if u < 0.85 else "tustin"
    Pd = ct.c2d(P, dt, method=method)
    A, B, C, D = ss_matrices(Pd)
    return method, statespace(A, B, C, D, dt)


def _draw_once(rng: np.random.Generator) -> tuple[ct.StateSpace, int, dict]:
    u = rng.random()
    size = 1 if u < 0.55 else (2 if u < 0.90 else 3)
    kind = str(rng.choice(["stable", "stable", "unstable", "nmp"]))
    biproper = bool(rng.random() < 0.15)
    order = int(rng.integers(1 if size == 1 else size, 6))
    if kind == "unstable" and order < 2:
        order = 2
    if kind == "nmp" and size > 1:
        order = max(order, size + 1)
    G = (_siso_plant(rng, order, kind, biproper) if size == 1
         else _mimo_plant(rng, size, order, kind, biproper))
    w1, wb = _w1(rng, size)
    w2_kind, W2 = _w2(rng, size)
    w3_kind, W3 = _w3(rng, size, wb)
    P = mixed_sensitivity_plant(G, _diag(w1), W2, W3)
    time_kind, P = _discretise(rng, P)
    features = {"size": size, "plant": kind, "order": order, "biproper": biproper,
                "W2": w2_kind, "W3": w3_kind, "time": time_kind}
    return P, size, features


def draw_problem(seed: int) -> RandomProblem:
    """The random mixed-sensitivity problem number ``seed`` (module docstring)."""
    rng = np.random.default_rng([int(seed), 20261217])
    for _ in range(50):
        P, size, features = _draw_once(rng)
        if 3 <= P.nstates <= MAX_STATES:
            break
    regular = not failed_assumptions(_continuous(P), size, size, needed_by="riccati")
    return RandomProblem(int(seed), P, size, size, features, bool(regular))


def draw_population(count: int, seed: int = 0) -> list[RandomProblem]:
    """``count`` draws, numbered ``seed·100000 + k`` (so populations of seeds differ)."""
    return [draw_problem(int(seed) * 100000 + k) for k in range(int(count))]


def _continuous(P: ct.StateSpace) -> ct.StateSpace:
    if P.dt in (0, None):
        return P
    return bilinear_to_continuous(P, tustin_alpha(P.dt))
