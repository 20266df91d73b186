"""The assumption checks name what fails, and only what fails."""

from __future__ import annotations

import control as ct
from conftest import G_N, seed_mixsens, seed_plant

from lmi_gimc import check_assumptions, failed_assumptions, mixed_sensitivity_plant


def names(P, **kw):
    return [a.name for a in failed_assumptions(P, 1, 1, **kw)]


def test_seed_singular_reports_d12():
    failed = failed_assumptions(seed_plant(None), 1, 1)
    assert [a.name for a in failed] == ["D12 full column rank"]
    assert "singular" in failed[0].meaning and "not attained" in failed[0].meaning
    assert failed[0].needed_by == "riccati"


def test_seed_regular_passes():
    assert names(seed_plant(0.1)) == []
    assert names(seed_mixsens(0.1)) == []


def test_closed_form_has_zero_at_dc():
    # With K0's integrator, S0(0) = 0, so P12 = [W1 S0 G; W2 S0; W3 S0 G] vanishes at s = 0.
    assert names(seed_plant(0.1, form="closed")) == ["P12 has no zeros on the stability boundary"]


def test_integrating_weight_is_undetectable():
    P = mixed_sensitivity_plant(G_N, ct.tf([1], [1, 0]), ct.tf(0.1, 1))
    failed = names(P, needed_by="all")
    assert "(C2, A) detectable" in failed


def test_d21_rank_deficient():
    # y measured without noise: D21 = 0
    P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 1.0], [0.0, 0.0]])
    assert "D21 full row rank" in names(P)


def test_report_is_readable():
    text = "\n".join(str(a) for a in check_assumptions(seed_plant(None), 1, 1))
    assert "[FAIL] D12 full column rank" in text and "[ok  ] D21 full row rank" in text


def test_only_needed_by_all_checks_the_first_two():
    """The LMI method's quick check: the same two results as the full check, nothing else."""
    for P in (seed_plant(None), mixed_sensitivity_plant(G_N, ct.tf([1], [1, 0]),
                                                        ct.tf(0.1, 1))):
        full = check_assumptions(P, 1, 1)
        quick = check_assumptions(P, 1, 1, only_needed_by_all=True)
        assert [a.needed_by for a in quick] == ["all", "all"]
        assert [(a.name, a.holds) for a in quick] == [(a.name, a.holds) for a in full[:2]]
