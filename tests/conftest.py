"""Shared fixtures: the seed problem's data, built directly (independent of problem files)."""

from __future__ import annotations

import control as ct
import pytest

from lmi_gimc import gimc_plant, mixed_sensitivity_plant

# Seed paper: "Robustification of GIMC based on the H∞ method for a hydraulic actuator",
# eqs. (17), (19)–(22).
G_N = ct.tf([9000.0], [1.0, 30.0, 700.0, 1000.0])
K0 = ct.tf([0.6458, 0.6458 * 1.516], [1.0, 0.0])
W1 = ct.tf([0.1111, 6.667, 100.0], [1.0, 2.0, 1.0])
W3 = ct.tf([9.494, 94.94], [1.0, 300.0])


def seed_plant(W2=None, form: str = "open"):
    """GIMC Q-design plant of the seed problem; W2 a constant or None (the paper: empty)."""
    return gimc_plant(G_N, K0, W1, None if W2 is None else ct.tf([float(W2)], [1.0]), W3,
                      form=form)


def seed_mixsens(W2=0.1):
    """Plain mixed-sensitivity plant of the seed (standard loop, G_N with W1, W2, W3)."""
    return mixed_sensitivity_plant(G_N, W1, None if W2 is None else ct.tf([float(W2)], [1.0]),
                                   W3)


def sp_example_2_11_plant():
    """python-control's robust_test.py mixsyn case: Skogestad–Postlethwaite example 2.11
    with ωB = 10, A = 1e-4, W2 = 1 (SB10AD: γ = 1.3659253)."""
    s = ct.tf([1, 0], 1)
    G = 200 / (10 * s + 1) / (0.05 * s + 1) ** 2
    W1 = (s / 1.5 + 10) / (s + 10 * 1e-4)
    return mixed_sensitivity_plant(G, W1, ct.tf(1, 1))


def sp_example_3_8_plant(wb1: float, wb2: float):
    """Skogestad–Postlethwaite example 3.8 (2×2), W1 = diag((s/1.5 + ωB)/(s + 1e-4·ωB)), W2 = 1."""
    G = ct.tf([[[1.0], [1.0]], [[2.0, 1.0], [2.0]]], [[[0.2, 1.2, 1.0]] * 2] * 2)

    def wp(wb):
        return ct.ss(ct.tf([1 / 1.5, wb], [1, wb * 1e-4]))

    return mixed_sensitivity_plant(G, ct.append(wp(wb1), wp(wb2)), ct.tf(1, 1))


@pytest.fixture
def seed_singular():
    return seed_plant(None)


@pytest.fixture
def seed_regular():
    return seed_plant(0.1)


def _has_slycot() -> bool:
    try:
        import slycot  # noqa: F401
    except ImportError:
        return False
    return True


#: slycot importable (python-control's hinfsyn, minreal and MIMO conversions need it)
HAS_SLYCOT = _has_slycot()


def pytest_collection_modifyitems(config, items):
    """Tests marked ``slycot`` (references from SB10AD/SB10DD/SB10HD) skip without it."""
    if HAS_SLYCOT:
        return
    skip = pytest.mark.skip(reason="slycot is not installed (pip install slycot)")
    for item in items:
        if "slycot" in item.keywords:
            item.add_marker(skip)
