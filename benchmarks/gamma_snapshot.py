"""γ figures of every problem file and a few population draws, as JSON, for comparing
two versions of the library (a refactor must leave them unchanged).

Usage (from the checkout to measure; it is imported from the current directory)::

    python benchmarks/gamma_snapshot.py OUT.json [SEED ...]
    python benchmarks/gamma_snapshot.py --compare BEFORE.json AFTER.json

Each entry ``"<problem>/<method>"`` (methods ``lmi`` and ``youla``; problems
``problems/*.toml`` through ``lmi_gimc.design_problem`` and ``draw_problem(seed)`` through
``lmi_gimc.hinfsyn``) holds ``[gamma_opt, gamma, gamma_opt_accuracy, gamma_target]``, or
the error's repr. ``--compare`` prints the largest relative difference.
"""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path.cwd()))

import lmi_gimc as lg  # noqa: E402
from lmi_gimc.population import draw_problem  # noqa: E402

METHODS = ("lmi", "youla")


def _figures(design) -> list:
    return [design.gamma_opt, design.gamma, design.gamma_opt_accuracy, design.gamma_target]


def snapshot(seeds: list[int]) -> dict:
    out = {}
    for path in sorted(Path("problems").glob("*.toml")):
        problem = lg.load_problem(path)
        for method in METHODS:
            try:
                out[f"{path.stem}/{method}"] = _figures(lg.design_problem(problem, method).design)
            except lg.LmiGimcError as err:
                out[f"{path.stem}/{method}"] = repr(err)
    for seed in seeds:
        p = draw_problem(seed)
        for method in METHODS:
            try:
                out[f"{p.name}/{method}"] = _figures(lg.hinfsyn(p.plant, p.nmeas, p.ncon,
                                                                method=method))
            except lg.LmiGimcError as err:
                out[f"{p.name}/{method}"] = repr(err)
    return out


def compare(before: dict, after: dict) -> float:
    worst = 0.0
    for key in sorted(set(before) | set(after)):
        a, b = before.get(key), after.get(key)
        if not (isinstance(a, list) and isinstance(b, list)):
            if a != b:
                print(f"{key}: {a!r} -> {b!r}")
                worst = float("inf")
            continue
        for x, y in zip(a, b, strict=True):
            if x is None or y is None:
                worst = worst if x == y else float("inf")
                continue
            scale = max(abs(x), abs(y))
            worst = max(worst, abs(x - y) / scale if scale else 0.0)
    return worst


def main(argv: list[str]) -> None:
    if argv[:1] == ["--compare"]:
        before, after = (json.loads(Path(f).read_text()) for f in argv[1:3])
        print(f"{len(before)} entries; largest relative difference {compare(before, after):.3g}")
        return
    warnings.simplefilter("ignore")
    data = snapshot([int(s) for s in argv[1:]])
    Path(argv[0]).write_text(json.dumps(data, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
