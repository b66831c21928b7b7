"""Text tables of a run's summary (the ``summary.json`` object): planned beside flown.

Pure formatting; the commands print what these return.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def _m(v: Any) -> str:
    return "-" if v is None else f"{float(v):.1f} m"


def _s(v: Any) -> str:
    return "-" if v is None else f"{float(v):.2f} s"


def planned_vs_flown(summary: Mapping[str, Any]) -> str:
    """Three-column table: figure, planned, flown."""
    planned_n = len(summary.get("planned_outages", []))
    rows = [
        ("", "planned", "flown"),
        ("length", _m(summary.get("planned_length_m")), _m(summary.get("flown_length_m"))),
        (
            "longest outage",
            _s(summary.get("planned_longest_outage_s")),
            _s(summary.get("flown_longest_outage_s")),
        ),
        (
            "outages",
            str(planned_n) if summary.get("planned_length_m") is not None else "-",
            str(len(summary.get("outages", []))),
        ),
        ("time over limit", "-", _s(summary.get("time_over_limit_s"))),
        ("handovers", "-", str(summary.get("handovers", 0))),
    ]
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    w2 = max(len(r[2]) for r in rows)
    return "\n".join(f"  {a.ljust(w0)}  {b.rjust(w1)}  {c.rjust(w2)}" for a, b, c in rows)


def outage_rows(summary: Mapping[str, Any], limit: int = 12) -> str:
    """One line per flown outage (the first ``limit``)."""
    outs = summary.get("outages", [])
    lines = []
    for i, o in enumerate(outs[:limit]):
        flag = "  OVER LIMIT" if o.get("over_limit") else ""
        where = " (at start)" if o.get("at_start") else " (at finish)" if o.get("at_finish") else ""
        lines.append(
            f"  {i + 1:>3}. t = {o['start_s']:8.2f} s  {o['duration_s']:6.2f} s  "
            f"{o['length_m']:7.1f} m{where}{flag}"
        )
    if len(outs) > limit:
        lines.append(f"  ... {len(outs) - limit} more")
    return "\n".join(lines)


def verdict_line(summary: Mapping[str, Any]) -> str:
    word = str(summary.get("verdict", "fail")).upper()
    return f"verdict: {word}: {summary.get('reason', '')}"
