"""The figures of every shipped problem file stay what they were: a regression guard for
refactors. Recorded γ_opt (LMI, with its stated accuracy) from the library at the commit
that split the LMI method into stages (benchmarks/gamma_snapshot.py before/after: equal);
independently, SP 2.11 and SP 3.8 agree with Riccati and slycot to 1e-6 and the seed's
infimum with the regularised Riccati sequence (README)."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

import lmi_gimc as lg

ROOT = Path(__file__).resolve().parents[1]

#: problem -> (γ_opt, stated accuracy) of the LMI method, recorded
RECORDED = {
    "hydraulic_actuator": (0.6572739298528496, 6.572739298528495e-07),
    "sp_distillation_lv": (0.500000002843596, 5.00000002843596e-07),
    "sp_example_2_11_siso": (1.3659251627207685, 1.445031690083809e-06),
    "sp_example_3_8_mimo": (2.795483436931905, 2.7954834369319046e-06),
}
#: the Youla method's promise on the shipped files: within 1 % of the optimum
YOULA_GAP = 0.01
#: Design.verified's allowance for the exact norm over its target
VERIFY_RTOL = 1e-6


def _design(name: str, method: str) -> lg.Design:
    problem = lg.load_problem(ROOT / "problems" / f"{name}.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # backoff notes, checked elsewhere
        return lg.design_problem(problem, method).design


@pytest.mark.parametrize("name", sorted(RECORDED))
def test_lmi_gamma_opt_unchanged(name):
    g0, a0 = RECORDED[name]
    d = _design(name, "lmi")
    assert d.verified
    # two brackets of the same optimum overlap
    assert abs(d.gamma_opt - g0) <= d.gamma_opt_accuracy + a0 + 1e-12 * g0
    assert g0 - a0 <= d.gamma * (1 + VERIFY_RTOL)  # no controller beats the optimum
    assert d.gamma <= d.gamma_target * (1 + VERIFY_RTOL)


@pytest.mark.parametrize("name", sorted(RECORDED))
def test_youla_within_its_promise_of_the_recorded_optimum(name):
    g0, a0 = RECORDED[name]
    d = _design(name, "youla")
    assert d.verified
    assert g0 - a0 <= d.gamma * (1 + VERIFY_RTOL)
    assert d.gamma <= (g0 + a0) * (1 + YOULA_GAP)
