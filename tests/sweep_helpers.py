"""Synthesis functions for the sweep tests, importable by worker processes as
``"sweep_helpers:<name>"`` (the tests directory is on ``sys.path`` under pytest, and spawned
workers inherit the parent's ``sys.path``)."""

from __future__ import annotations

import os
import time

import numpy as np

from lmi_gimc import hinfsyn

#: The largest |D| entry of the seed's Q-design plant with W2 = 0.1 is max(1, |W1(j∞)|), with
#: |W1(j∞)| = 0.1111·dc_gain/100: at most 1.12 for W1.dc_gain <= 1000, 11.1 for 1e4.
CRASH_ABOVE = 10.0


def crash_on_large_w1(P, nmeas, ncon, **options):
    """Kill the worker process (as a segfault or the OOM killer would) when the plant's
    feedthrough exceeds :data:`CRASH_ABOVE`; otherwise the Riccati design."""
    if np.max(np.abs(P.D)) > CRASH_ABOVE:
        os._exit(3)
    return hinfsyn(P, nmeas, ncon, method="riccati", **options)



#: Seconds :func:`slow_on_large_w1` waits at a large W1 (far longer than the test that
#: interrupts it takes to send the interrupt).
SLOW_SECONDS = 120.0


def slow_on_large_w1(P, nmeas, ncon, **options):
    """The Riccati design, after :data:`SLOW_SECONDS` of sleep where the plant's feedthrough
    exceeds :data:`CRASH_ABOVE` (a stand-in for one long point among quick ones)."""
    if np.max(np.abs(P.D)) > CRASH_ABOVE:
        time.sleep(SLOW_SECONDS)
    return hinfsyn(P, nmeas, ncon, method="riccati", **options)
