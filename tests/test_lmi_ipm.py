"""The LMI method on the structured interior point (``interface="ipm"``): the same
invariants as on Clarabel, on a seeded population and on a plant of the size where
``interface="auto"`` chooses it."""

from __future__ import annotations

import warnings

import control as ct
import numpy as np
import pytest

import lmi_gimc as lg
from lmi_gimc.population import draw_population
from lmi_gimc.synthesis.lmi import IPM_MIN_STATES, compiled_lmi
from lmi_gimc.synthesis.riccati import gamma_lower_bound

POPULATION = [p for p in draw_population(80, 12) if p.plant.nstates <= 6][:6]
SLACK = 1e-9


def _design(P, nmeas, ncon, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # a backoff not reached is reported
        return lg.hinfsyn(P, nmeas, ncon, method="lmi", **kw)


def _scaling_plant(n_plant: int, seed: int):
    """A random stable 2 × 2 plant with the weights of benchmarks/run.py's scaling
    family (W1 = (s/1.5 + 1)/(s + 1e-3), W2 = 0.1, W3 = 10 (s + 2)/(s + 200))."""
    rng = np.random.default_rng(seed)
    poles = -np.logspace(-1, 1.5, n_plant)
    Q, _ = np.linalg.qr(rng.standard_normal((n_plant, n_plant)))
    G = ct.ss(Q @ np.diag(poles) @ Q.T, rng.standard_normal((n_plant, 2)),
              rng.standard_normal((2, n_plant)), np.zeros((2, 2)))
    s = ct.tf("s")
    W1 = ct.append(*[ct.ss((s / 1.5 + 1) / (s + 1e-3))] * 2)
    W3 = ct.append(*[ct.ss(10 * (s + 2) / (s + 200))] * 2)
    return lg.mixed_sensitivity_plant(G, W1, 0.1 * np.eye(2), W3)


def test_auto_interface_chooses_the_structured_ipm_from_its_size_on():
    big = compiled_lmi(IPM_MIN_STATES, 4, 2, 6, 2)
    small = compiled_lmi(IPM_MIN_STATES - 1, 4, 2, 6, 2)
    assert (big.interface, small.interface) == ("ipm", "direct")
    assert compiled_lmi(IPM_MIN_STATES, 4, 2, 6, 2, interface="direct").interface == "direct"
    with pytest.raises(lg.LmiGimcError, match="interface must be"):
        compiled_lmi(4, 1, 1, 1, 1, interface="structured")


@pytest.mark.parametrize("p", POPULATION, ids=lambda p: p.name)
def test_ipm_interface_keeps_the_invariants_on_a_population(p):
    d = _design(p.plant, p.nmeas, p.ncon, interface="ipm")
    assert d.info["interface"] == "ipm"
    assert d.stable and d.verified
    acc = d.gamma_opt_accuracy
    assert d.gamma_opt - acc <= d.gamma * (1 + SLACK)
    assert d.gamma_opt + acc >= gamma_lower_bound(p.plant, p.nmeas, p.ncon)["bound"] * (
        1 - SLACK)
    if p.regular:
        r = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
        assert abs(d.gamma_opt - r.gamma_opt) <= acc + r.gamma_opt_accuracy


def _assert_matches_riccati(d, P) -> None:
    """Verified, γ_opt within 1e-5 of the Riccati optimum (the issue's requirement on
    regular problems), and the stated accuracy honest."""
    assert d.stable and d.verified
    r = lg.hinfsyn(P, 2, 2, method="riccati")
    err = abs(d.gamma_opt - r.gamma_opt)
    assert err <= 1e-5 * r.gamma_opt
    assert err <= d.gamma_opt_accuracy + r.gamma_opt_accuracy
    assert d.gamma_opt - d.gamma_opt_accuracy <= d.gamma * (1 + SLACK)


def test_ipm_design_of_a_20_state_plant_matches_riccati():
    P = _scaling_plant(16, 3)
    assert P.nstates == 20
    d = _design(P, 2, 2)  # interface="auto"
    assert d.info["interface"] == "ipm"
    _assert_matches_riccati(d, P)
    # a second run starts from the first run's first pass, not from a new solve of it
    passes = d.info["gamma_passes"]
    reused = [p for p in passes if p.get("note", "").startswith("the first run's first pass")]
    assert reused and all(p["gamma"] == passes[0]["gamma"]
                          and p["solve_time"] == passes[0]["solve_time"] for p in reused)


def test_certified_bracket_of_a_20_state_plant_holds_the_riccati_optimum_tightly():
    """The certified bracket around the Riccati optimum and 1.2e-5 wide: the lower end
    from the better of the unscaled and the Jacobi-scaled dual repairs, the upper from
    the pass whose solution has the least rounding allowance."""
    P = _scaling_plant(16, 0)
    d = _design(P, 2, 2)
    r = lg.hinfsyn(P, 2, 2, method="riccati")
    b = d.info["gamma_bounds"]
    assert b["lower"] <= r.gamma_opt * (1 + SLACK) <= b["upper"] * (1 + 2 * SLACK)
    assert b["upper"] - b["lower"] <= 1.2e-5 * r.gamma_opt
    assert d.gamma_opt_accuracy <= 1.2e-5 * d.gamma_opt


def test_one_gamma_run_skips_the_second_run_and_stays_honest():
    P = _scaling_plant(16, 3)
    d = _design(P, 2, 2, gamma_runs=1)
    passes = d.info["gamma_passes"]
    assert passes and not any(p.get("note", "").startswith("the first run's first pass")
                              for p in passes)
    _assert_matches_riccati(d, P)


@pytest.mark.parametrize("bad", [0, 3, True, 1.5, 2.0, np.True_, np.array([1, 2])])
def test_gamma_runs_other_than_one_or_two_is_refused_by_name(bad):
    with pytest.raises(lg.OptionError, match="gamma_runs must be 1 or 2"):
        lg.hinfsyn(_scaling_plant(2, 0), 2, 2, method="lmi", gamma_runs=bad)


@pytest.mark.parametrize("seed", [1, 6])
def test_upper_bounds_from_the_interior_point_iterates_are_certified(seed):
    """On scaling plants of 20 states the passes' iterates give certified upper bounds
    (above the Riccati optimum), the bracket holds the optimum and the stated accuracy
    stays within 2e-5 relative."""
    P = _scaling_plant(16, seed)
    d = _design(P, 2, 2)
    g = lg.hinfsyn(P, 2, 2, method="riccati").gamma_opt
    b = d.info["gamma_bounds"]
    from_iterates = [e["gamma"] for e in b["upper_log"] if e.get("iterates")]
    assert from_iterates
    assert all(u >= g * (1 - SLACK) for u in from_iterates)
    assert b["lower"] <= g * (1 + SLACK) <= b["upper"] * (1 + 2 * SLACK)
    assert d.gamma_opt_accuracy <= 2e-5 * g
