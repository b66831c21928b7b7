"""The verdict on a flight: planned beside flown, and the mission's rules on the flown track.

:func:`judge` works from plain figures so that ``tether review`` can judge a log it has
re-measured; :func:`judge_run` is the in-memory shortcut. The summary of a judged run
(``summary.json``) is :class:`telemetry.summary.Summary`.
"""

from __future__ import annotations

from flightsim.track import FlownTrack
from planning.records import Plan
from telemetry.records import (
    TIME_TOL_S,
    LinkTrace,
    Verdict,
    duration_text,
    longest_outage_m,
    longest_outage_s,
    time_over_limit_s,
)


def judge(
    trace: LinkTrace,
    *,
    max_disconnect_s: float,
    min_reconnect_s: float,
    planned_feasible: bool,
    planned_length_m: float | None,
    planned_longest_outage_s: float | None,
    flight_status: str,
    flight_reason: str = "",
    plan_reason: str = "",
) -> Verdict:
    """Judge the flown ``trace`` against the mission's rules.

    The flown outages are judged under the merged reading of tau_min
    (:func:`~telemetry.records.merge_outages`): a reconnection shorter than
    ``min_reconnect_s`` does not end an outage, the outages on either side of it and the
    reconnection are one outage. A verdict fails for each of: an infeasible plan, a flight
    that did not complete, a judged outage longer than ``max_disconnect_s`` (+
    :data:`~telemetry.records.TIME_TOL_S`), a short reconnection that could not be joined (no
    outage recorded on one side of it: a hole in a reviewed log's samples).

    Parameters
    ----------
    trace : LinkTrace
        The link along the flown track.
    max_disconnect_s, min_reconnect_s : float
        ``tau_max`` and ``tau_min`` (s).
    planned_feasible : bool
        The checker's verdict on the plan.
    planned_length_m, planned_longest_outage_s : float or None
        The plan's figures (m, s); ``None`` when there was no planned path.
    flight_status, flight_reason : str
        How the flight ended (``"completed"`` or a failure, see ``flightsim.track``).
    plan_reason : str
        Why the plan is infeasible, quoted in the verdict.
    """
    reasons: list[str] = []
    if not planned_feasible:
        reasons.append("the plan is infeasible" + (f": {plan_reason}" if plan_reason else ""))
    if flight_status != "completed":
        reasons.append(f"flight {flight_status}" + (f": {flight_reason}" if flight_reason else ""))
    judged = trace.merged(min_reconnect_s)
    over = [o for o in judged.outages if o.duration_s > max_disconnect_s + TIME_TOL_S]
    if over:
        worst = max(over, key=lambda o: o.duration_s)
        joined = sum(worst.start_s <= s.start_s <= worst.end_s for s in judged.merged)
        across = (
            f", {joined + 1} outages joined across reconnection(s) shorter than "
            f"{min_reconnect_s:g} s"
            if joined
            else ""
        )
        reasons.append(
            f"{len(over)} outage(s) over the {max_disconnect_s:g} s limit; longest "
            f"{worst.duration_s:.2f} s ({worst.length_m:.0f} m) from t = {worst.start_s:.1f} s"
            + across
        )
    short = judged.unmerged
    if short:
        first = short[0]
        reasons.append(
            f"{len(short)} reconnection(s) shorter than {min_reconnect_s:g} s without an "
            f"outage recorded on both sides; first {duration_text(first.duration_s)} at "
            f"t = {first.start_s:.1f} s"
        )
    return Verdict(
        passed=not reasons,
        reasons=tuple(reasons),
        max_disconnect_s=max_disconnect_s,
        min_reconnect_s=min_reconnect_s,
        planned_feasible=planned_feasible,
        planned_length_m=planned_length_m,
        flown_length_m=trace.length_m,
        planned_longest_outage_s=planned_longest_outage_s,
        flown_longest_outage_s=longest_outage_s(judged.outages),
        flown_longest_outage_m=longest_outage_m(judged.outages),
        time_over_limit_s=time_over_limit_s(judged.outages, max_disconnect_s),
        short_reconnects=short,
        flight_status=flight_status,
        flight_reason=flight_reason,
        outages=judged.outages,
        merged_reconnects=judged.merged,
    )


def judge_run(plan: Plan, track: FlownTrack, trace: LinkTrace) -> Verdict:
    """:func:`judge` with the figures taken from the plan and the flight."""
    return judge_plan(plan, track.status, track.reason, trace)


def judge_plan(plan: Plan, flight_status: str, flight_reason: str, trace: LinkTrace) -> Verdict:
    """:func:`judge` with the figures taken from the plan, the flight ended as stated."""
    planned_out = plan.longest_outage_s
    return judge(
        trace,
        max_disconnect_s=plan.max_disconnect_s,
        min_reconnect_s=plan.min_reconnect_s,
        planned_feasible=plan.feasible,
        planned_length_m=plan.length_m,
        planned_longest_outage_s=planned_out,
        flight_status=flight_status,
        flight_reason=flight_reason,
        plan_reason=plan.reason,
    )
