"""The seed's robustness trade-off table: the GIMC cost under each set of constraints.

    PYTHONPATH=. python benchmarks/robust_gimc_table.py [--method youla|lmi]
        [--program kyp|grid] [--pole 50] [--order 12]

One row per constraint set (none, ‖T‖∞ ≤ 1, ‖T‖∞ ≤ 1 and ‖T_ud‖∞ ≤ 10, ‖T_ud‖∞ ≤ 10),
every figure exact on the delivered GIMC loop: the method's level, the exact cost, the
rejection improvement at 0.1 rad/s, ‖T‖∞ and ‖T_ud‖∞, the fastest pole of Q, the time.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import lmi_gimc as lg
from lmi_gimc.bases import Laguerre

SEED = Path(__file__).resolve().parents[1] / "problems" / "hydraulic_actuator.toml"
ROWS = (("none (pole_radius = 1e3 only)", {"pole_radius": 1e3}),
        ("||T|| <= 1", {"robust_stability": True}),
        ("||T|| <= 1, ||T_ud|| <= 10", {"robust_stability": True, "control_bound": 10.0}),
        ("||T_ud|| <= 10", {"control_bound": 10.0}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="youla", choices=("youla", "lmi"))
    ap.add_argument("--pole", type=float, default=50.0)
    ap.add_argument("--order", type=int, default=12)
    ap.add_argument("--program", default="kyp", choices=("kyp", "grid"),
                    help="method youla: one LMI per channel, or the gridded SOCP")
    args = ap.parse_args()
    problem = lg.load_problem(SEED)
    opts = ({"basis": Laguerre(args.pole, args.order), "youla_program": args.program}
            if args.method == "youla" else {})
    print(f"method {args.method}" + (f" ({args.program}), Laguerre pole {args.pole:g}, "
                                     f"{args.order + 1} functions" if opts else ""))
    print("| constraints | level | exact cost | rejection 0.1 rad/s (dB) | ||T|| | "
          "||T_ud|| | fastest Q pole | time (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for label, kw in ROWS:
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                g = lg.design_gimc(problem, args.method, **kw, **opts)
        except lg.LmiGimcError as err:
            print(f"| {label} | failed: {type(err).__name__}: {str(err)[:80]} |")
            continue
        s = g.summary()
        print(f"| {label} | {s['gamma_method']:.4g} | {s['gamma_exact']:.4g} | "
              f"{s['rejection_improvement_db']['0.1']:.2f} | "
              f"{s['robust_stability']['GIMC']['peak']:.6g} | "
              f"{s['control_gain']['GIMC']:.4g} | {s['fastest_Q_pole']:.3g} | "
              f"{time.perf_counter() - t0:.1f} |")


if __name__ == "__main__":
    main()
