"""Compare one method's results in two raw campaign files (``stress.py --raw``).

Per draw in both files: the same status, and the exact norm within 1e-6 relative.

    python benchmarks/compare_raw.py OLD.jsonl.gz NEW.jsonl.gz [METHOD]   (default youla)
"""

from __future__ import annotations

import gzip
import json
import sys


def _load(path: str, method: str) -> dict[int, dict]:
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as f:
        rows = (json.loads(line) for line in f)
        return {r["seed"]: r["results"][method] for r in rows if method in r["results"]}


def main(argv: list[str]) -> int:
    method = argv[2] if len(argv) > 2 else "youla"
    old, new = _load(argv[0], method), _load(argv[1], method)
    changed = 0
    for seed in sorted(set(old) & set(new)):
        a, b = old[seed], new[seed]
        ga, gb = a.get("gamma"), b.get("gamma")
        differs = ga is not None and gb is not None and abs(ga - gb) > 1e-6 * abs(ga)
        if a["status"] != b["status"] or differs:
            changed += 1
            print(seed, a["status"], b["status"], ga, gb)
    print(f"{method}: {len(set(old) & set(new))} draws in both, {changed} changed")
    return int(changed > 0)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
