"""How the log's times and project channels are encoded, and read back (no I/O here).

Times: simulation seconds become integer nanoseconds (:func:`ns`) after the mission epoch
(:func:`epoch_ns`). The project channels (:mod:`telemetry.schemas`) carry compact JSON text:
the per-sample ones are formatted a column at a time (:func:`column`, :func:`json_rows`: a
value that is not finite is left out of its message, as the schemas allow), the rare ones
with :func:`to_json`. ``/plan`` and ``/summary`` carry ``plan.json`` and ``summary.json`` in
the schemas' shape (:func:`plan_message`, :func:`summary_message`); ``tether review`` turns
them back into those files' objects (:func:`plan_json_from_message`,
:func:`summary_json_from_message`) for ``Plan.from_json`` and ``Summary.from_json``.
:mod:`telemetry.messages` makes a run's messages with these; :mod:`telemetry.mcap_log`
writes them.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from datetime import datetime
from typing import Any

import numpy as np
from numpy.typing import NDArray

from telemetry.schemas import NULLABLE_SUMMARY
from telemetry.summary import Summary


def ns(t_s: float) -> int:
    """Simulation seconds to integer nanoseconds (never negative)."""
    return max(0, int(round(t_s * 1e9)))


def epoch_ns(start_time: str) -> int:
    """The mission epoch (an RFC 3339 UTC time, checked by the scenario reader) in ns since
    the Unix epoch."""
    m = re.fullmatch(r"(\d{4}-\d{2}-\d{2})[Tt ](\d{2}:\d{2}:\d{2})(?:\.(\d+))?.*", start_time)
    if m is None:
        raise ValueError(f"not an RFC 3339 time: {start_time!r}")
    whole = datetime.fromisoformat(f"{m[1]}T{m[2]}+00:00").timestamp()
    return int(whole) * 1_000_000_000 + int((m[3] or "0")[:9].ljust(9, "0"))


def to_json(obj: Any) -> bytes:
    """Compact JSON (UTF-8) of a JSON-ready value; NaN or inf is a ValueError."""
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).encode()


def stamp(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


# -- the project channels' JSON ------------------------------------------------------------------


def column(values: NDArray[np.float64], spec: bytes) -> list[bytes | None]:
    """Each value formatted with ``spec`` (``b"%.3f"``); ``None`` (left out) where it is not
    finite."""
    v = np.asarray(values, dtype=np.float64)
    out: list[bytes | None] = list(map(spec.__mod__, v.tolist()))
    bad = np.flatnonzero(~np.isfinite(v)).tolist()
    for i in bad:
        out[i] = None
    return out


def json_rows(fields: Sequence[tuple[str, Sequence[bytes | None]]]) -> list[bytes]:
    """Row ``i``'s JSON object from every field's ``i``-th JSON value text (``None``: the
    field is left out of that row)."""
    keys = [json.dumps(k).encode() + b":" for k, _ in fields]
    columns = [v for _, v in fields]
    if not any(None in c for c in columns):  # every field in every row: one %-template
        template = b"{" + b",".join(k.replace(b"%", b"%%") + b"%b" for k in keys) + b"}"
        return list(map(template.__mod__, zip(*columns, strict=True)))
    out = []
    for values in zip(*columns, strict=True):
        out.append(
            b"{"
            + b",".join([k + v for k, v in zip(keys, values, strict=True) if v is not None])
            + b"}"
        )
    return out


def plan_message(plan_json: Mapping[str, Any]) -> dict[str, Any]:
    """``plan.json``'s object as ``/plan`` carries it (:data:`telemetry.schemas.PLAN`):
    waypoints as ``{x_m, y_m}``, stats as name/JSON rows, missing figures left out."""
    out = {k: v for k, v in plan_json.items() if v is not None and k not in ("waypoints_m",)}
    out["waypoints"] = [{"x_m": x, "y_m": y} for x, y in plan_json.get("waypoints_m", [])]
    out["stats"] = [
        {"name": str(k), "value_json": json.dumps(v, allow_nan=False)}
        for k, v in dict(plan_json.get("stats", {})).items()
    ]
    return out


def plan_json_from_message(msg: Any) -> Any:
    """:func:`plan_message` undone (also reads the older ``/plan``, which was ``plan.json``'s
    object); a value of the wrong shape is handed on for ``Plan.from_json`` to name."""
    if not isinstance(msg, dict) or "waypoints" not in msg:
        return msg
    out = {k: v for k, v in msg.items() if k != "waypoints"}
    wps = msg["waypoints"]
    if isinstance(wps, list) and all(isinstance(w, dict) for w in wps):
        out["waypoints_m"] = [[w.get("x_m"), w.get("y_m")] for w in wps]
    else:
        out["waypoints_m"] = wps
    stats = msg.get("stats", [])
    if isinstance(stats, list):
        try:
            out["stats"] = {str(s["name"]): json.loads(s["value_json"]) for s in stats}
        except (KeyError, TypeError, ValueError):
            out["stats"] = stats
    for key in ("length_m", "longest_outage_m"):
        out.setdefault(key, None)
    return out


def summary_message(summary: Summary) -> dict[str, Any]:
    return {k: v for k, v in summary.to_json().items() if v is not None}


def summary_json_from_message(msg: Any) -> Any:
    if isinstance(msg, dict):
        return {k: None for k in NULLABLE_SUMMARY} | msg
    return msg
