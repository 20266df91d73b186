"""How far the blocks P12, P21 of random mixed-sensitivity channels sit from the
vanishing rule of :func:`lmi_gimc.synthesis.multiobjective.specs.fixed_gain`.

For every draw, every performance output and every boundary point (s = 0, ∞; z = ±1) the
ratio of the block's value to the size of the terms it sums is collected; the rule flags
a ratio below ``VANISH_RTOL``. The histogram shows whether any ratio lies near it.

    python benchmarks/fixed_gain_margins.py [N] [SEED]      (default 200 draws of seed 5)
"""

from __future__ import annotations

import sys

import numpy as np

import lmi_gimc as lg
from lmi_gimc.population import draw_population
from lmi_gimc.synthesis.multiobjective import specs
from lmi_gimc.systems import partition


def ratios(P, nmeas: int, ncon: int) -> list[float]:
    b = partition(P, nmeas, ncon)
    out = []
    for i in range(b.nz):
        ch = specs.channel_blocks(lg.Hinf(z=[i]), b)
        for s0 in ((1.0, -1.0) if b.dt else (0.0, np.inf)):
            for C, B, D in ((ch.C1, b.B2, ch.D12), (b.C2, ch.B1, ch.D21)):
                v = specs._block(b, C, B, D, s0, specs._roll_off(b))
                if v is not None and v[1] > 0:
                    out.append(float(np.linalg.norm(v[0], 2) / v[1]))
    return out


def main(argv) -> int:
    n = int(argv[0]) if argv else 200
    seed = int(argv[1]) if len(argv) > 1 else 5
    r = np.array([x for p in draw_population(n, seed) for x in ratios(p.plant, p.nmeas, p.ncon)])
    edges = [0.0, 1e-16, 1e-13, 1e-10, 1e-6, 1e-3, np.inf]
    print(f"{n} draws of seed {seed}: {r.size} blocks at boundary points "
          f"(rule: vanishing below {specs.VANISH_RTOL:g})")
    print(f"  exactly 0: {int(np.sum(r == 0))}")
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        print(f"  ({lo:g}, {hi:g}]: {int(np.sum((r > lo) & (r <= hi)))}")
    above = r[r > specs.VANISH_RTOL]
    below = r[(r > 0) & (r <= specs.VANISH_RTOL)]
    print(f"  largest flagged: {below.max() if below.size else 0:.3g}; "
          f"smallest not flagged: {above.min() if above.size else float('nan'):.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
