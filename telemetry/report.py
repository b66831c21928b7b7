"""Text tables of a run's :class:`~telemetry.summary.Summary`: planned beside flown.

Pure formatting; the commands print what these return.
"""

from __future__ import annotations

from telemetry.records import duration_text
from telemetry.summary import Summary


def _m(v: float | None) -> str:
    return "-" if v is None else f"{v:.1f} m"


def _s(v: float | None) -> str:
    return "-" if v is None else f"{v:.2f} s"


def planned_vs_flown(summary: Summary) -> str:
    """Three-column table: figure, planned, flown."""
    s = summary
    rows = [
        ("", "planned", "flown"),
        ("length", _m(s.planned_length_m), _m(s.flown_length_m)),
        ("longest outage", _s(s.planned_longest_outage_s), _s(s.flown_longest_outage_s)),
        (
            "outages",
            str(len(s.planned_outages)) if s.planned_length_m is not None else "-",
            str(len(s.outages)),
        ),
        ("time over limit", "-", _s(s.time_over_limit_s)),
        ("handovers", "-", str(s.handovers)),
    ]
    if s.min_reconnect_s > 0:  # the reconnections the merged reading of tau_min joined
        rows.append(("short reconnections merged", "-", _merged(s)))
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    w2 = max(len(r[2]) for r in rows)
    return "\n".join(f"  {a.ljust(w0)}  {b.rjust(w1)}  {c.rjust(w2)}" for a, b, c in rows)


def _merged(summary: Summary) -> str:
    """How many reconnections shorter than tau_min were merged, and the shortest."""
    m = summary.merged_reconnects
    if not m:
        return "0"
    return f"{len(m)} (shortest {duration_text(min(r.duration_s for r in m))})"


def outage_rows(summary: Summary, limit: int = 12) -> str:
    """One line per flown outage as judged (the first ``limit``)."""
    outs = summary.outages
    lines = []
    for i, o in enumerate(outs[:limit]):
        flag = "  OVER LIMIT" if o.over_limit else ""
        where = " (at start)" if o.at_start else " (at finish)" if o.at_finish else ""
        lines.append(
            f"  {i + 1:>3}. t = {o.start_s:8.2f} s  {o.duration_s:6.2f} s  "
            f"{o.length_m:7.1f} m{where}{flag}"
        )
    if len(outs) > limit:
        lines.append(f"  ... {len(outs) - limit} more")
    return "\n".join(lines)


def verdict_line(summary: Summary) -> str:
    return f"verdict: {summary.verdict.upper()}: {summary.reason}"
