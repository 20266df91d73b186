"""Plain, standard-JSON data from the library's results.

:func:`to_jsonable` turns numpy values, systems, dataclasses and mappings into lists,
dicts, numbers, strings, booleans and None that :func:`json.dumps` writes as standard JSON
(``allow_nan=False`` holds): NaN becomes ``None`` and ±∞ the strings ``"inf"`` and
``"-inf"``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import control as ct
import numpy as np

__all__ = ["to_jsonable", "statespace_dict"]


def statespace_dict(sys: ct.StateSpace) -> dict[str, Any]:
    """``{"A", "B", "C", "D", "dt"}`` of a state-space system (``dt`` 0: continuous)."""
    dt = sys.dt
    return {"A": to_jsonable(np.asarray(sys.A, dtype=float)),
            "B": to_jsonable(np.asarray(sys.B, dtype=float)),
            "C": to_jsonable(np.asarray(sys.C, dtype=float)),
            "D": to_jsonable(np.asarray(sys.D, dtype=float)),
            "dt": True if dt is True else (0.0 if dt in (None, 0) else float(dt))}


def _number(x: float) -> Any:
    if math.isnan(x):
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def to_jsonable(obj: Any) -> Any:
    """The value as standard-JSON data (module docstring)."""
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return _number(float(obj))
    if isinstance(obj, complex | np.complexfloating):
        return {"re": _number(float(obj.real)), "im": _number(float(obj.imag))}
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()] if obj.ndim else to_jsonable(obj.item())
    if isinstance(obj, ct.StateSpace):
        return statespace_dict(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | set | frozenset):
        return [to_jsonable(v) for v in obj]
    return str(obj)
