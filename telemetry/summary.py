"""The run's last record: :class:`Summary`, what ``summary.json`` and the log's ``/summary`` hold.

The pipeline ends here: ``Scenario -> Plan -> FlownTrack -> LinkTrace -> Verdict -> Summary``.
Every stage that writes or reads a summary (the runner, ``tether review``, sweeps, the
commands' tables, the MCAP and rerun sinks) goes through this record, so its keys are listed
once (:data:`SUMMARY_KEYS`) and ``summary.json`` is ``Summary.to_json()``.

``from_json`` reads a summary back (from ``summary.json`` or a log) by its fields'
declarations (:func:`scenarios.fields.read_record`): a missing key or a value of the wrong
type is a :class:`~scenarios.errors.InputError` that names the key, never a ``KeyError``
later.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from planning.records import Plan
from scenarios.fields import Read, read_record
from telemetry.records import LinkTrace, Verdict, VerdictWord


@dataclass(frozen=True)
class PlannedOutage:
    """An outage run of the plan: where it starts along the path (m), how long it is (m), and
    its duration at the planned speed (s)."""

    start_m: float
    length_m: float
    duration_s: float

    def to_json(self) -> dict[str, float]:
        return {"start_m": self.start_m, "length_m": self.length_m, "duration_s": self.duration_s}


@dataclass(frozen=True)
class OutageSummary:
    """A flown outage as the summary gives it (:meth:`FlownOutage.to_json`); ``over_limit``:
    longer than the limit beyond the time tolerance."""

    start_s: float
    end_s: float
    duration_s: float
    start_m: float
    length_m: float
    at_start: bool
    at_finish: bool
    over_limit: bool

    def to_json(self) -> dict[str, float | bool]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class HandoverEvent:
    """A change of serving station at ``t_s`` (s), ``s_m`` (m) along the flown track."""

    t_s: float
    s_m: float
    from_station: str = field(metadata={"key": "from"})
    to_station: str = field(metadata={"key": "to"})

    def to_json(self) -> dict[str, float | str]:
        return {"t_s": self.t_s, "s_m": self.s_m, "from": self.from_station, "to": self.to_station}


@dataclass(frozen=True)
class ShortReconnect:
    """A connected stretch after an outage shorter than ``tau_min``: in ``merged_reconnects``
    one the verdict joined with the outages around it, in ``short_reconnects`` one it could
    not (no outage recorded on one side), which breaks the tau_min rule."""

    start_s: float
    duration_s: float
    start_m: float

    def to_json(self) -> dict[str, float]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Summary:
    """The verdict on one run, planned beside flown (SI units in every name).

    ``feasible``: the checker's verdict on the plan. ``flight_status``: how the flight ended
    (``completed``, a failure, ``not-flown`` when the plan had no path, ``unknown`` for a log
    cut before its end). ``planned_length_m`` and ``planned_longest_outage_s`` are ``None``
    when there was no planned path. ``verdict`` is ``"pass"`` only when every rule held;
    ``reason`` says why not (or sums up the pass). ``outages`` are the flown outages as
    judged: joined across each reconnection shorter than ``tau_min``, which
    ``merged_reconnects`` lists (the merged reading of tau_min, ``docs/problem.md``).
    """

    scenario: str
    method: str
    airframe: str
    link_model: str
    seed: int
    feasible: bool
    planned_length_m: float | None
    flown_length_m: float
    flight_status: str
    flight_reason: str
    duration_s: float
    max_disconnect_s: float
    min_reconnect_s: float
    planned_longest_outage_s: float | None
    flown_longest_outage_s: float
    flown_longest_outage_m: float
    time_over_limit_s: float
    planned_outages: tuple[PlannedOutage, ...]
    outages: tuple[OutageSummary, ...]
    handover_events: tuple[HandoverEvent, ...]
    short_reconnects: tuple[ShortReconnect, ...]
    verdict: VerdictWord
    reason: str
    outage_definition: str = "threshold"
    degraded_s: float = 0.0
    merged_reconnects: tuple[ShortReconnect, ...] = ()

    @property
    def passed(self) -> bool:
        return self.verdict == "pass"

    @property
    def handovers(self) -> int:
        return len(self.handover_events)

    def to_json(self) -> dict[str, Any]:
        """The ``summary.json`` object (JSON-ready: finite floats, plain types), keys in the
        order of :data:`SUMMARY_KEYS`."""
        out: dict[str, Any] = {}
        for key in SUMMARY_KEYS:
            value = self.handovers if key == "handovers" else getattr(self, key)
            if isinstance(value, tuple):
                value = [v.to_json() for v in value]
            out[key] = value
        return out

    @classmethod
    def from_json(cls, obj: object, where: str = "summary") -> Summary:
        """Read a ``summary.json`` object back; one :class:`~scenarios.errors.InputError`
        naming the key when a key is missing or holds the wrong type."""
        return read_record(cls, obj, where)

    def check_read(self, read: Read) -> tuple[str, str] | None:
        """:func:`~scenarios.fields.build`'s hook: ``handovers``, a key but no field, must be
        the number of ``handover_events``."""
        n = read("handovers", int)
        return None if n == self.handovers else ("handovers", f"{n} but {self.handovers} events")


#: The keys of ``summary.json``, in the order it writes them (the one list; ``handovers`` is
#: the number of ``handover_events``).
SUMMARY_KEYS: tuple[str, ...] = (
    "scenario",
    "method",
    "airframe",
    "link_model",
    "seed",
    "feasible",
    "planned_length_m",
    "flown_length_m",
    "flight_status",
    "flight_reason",
    "duration_s",
    "max_disconnect_s",
    "min_reconnect_s",
    "planned_longest_outage_s",
    "flown_longest_outage_s",
    "flown_longest_outage_m",
    "time_over_limit_s",
    "planned_outages",
    "outages",
    "handovers",
    "handover_events",
    "short_reconnects",
    "verdict",
    "reason",
    "outage_definition",
    "degraded_s",
    "merged_reconnects",
)


def summarise(
    verdict: Verdict,
    trace: LinkTrace,
    *,
    scenario: str,
    method: str,
    airframe: str,
    seed: int,
    planned: tuple[PlannedOutage, ...] = (),
) -> Summary:
    """The summary of a judged run."""
    limit = verdict.max_disconnect_s
    return Summary(
        scenario=scenario,
        method=method,
        airframe=airframe,
        link_model=trace.model,
        seed=seed,
        feasible=verdict.planned_feasible,
        planned_length_m=verdict.planned_length_m,
        flown_length_m=verdict.flown_length_m,
        flight_status=verdict.flight_status,
        flight_reason=verdict.flight_reason,
        duration_s=float(trace.t_s[-1] - trace.t_s[0]) if trace.n else 0.0,
        max_disconnect_s=limit,
        min_reconnect_s=verdict.min_reconnect_s,
        planned_longest_outage_s=verdict.planned_longest_outage_s,
        flown_longest_outage_s=verdict.flown_longest_outage_s,
        flown_longest_outage_m=verdict.flown_longest_outage_m,
        time_over_limit_s=verdict.time_over_limit_s,
        planned_outages=planned,
        outages=tuple(
            read_record(OutageSummary, o.to_json(limit), "outage") for o in verdict.outages
        ),
        handover_events=tuple(
            HandoverEvent(
                h.t_s, h.s_m, trace.station_names[h.from_station], trace.station_names[h.to_station]
            )
            for h in trace.handovers
        ),
        short_reconnects=tuple(
            ShortReconnect(s.start_s, s.duration_s, s.start_m) for s in verdict.short_reconnects
        ),
        verdict=verdict.word,
        reason=verdict.reason,
        outage_definition=(
            trace.outage_rule.definition if trace.outage_rule is not None else "threshold"
        ),
        degraded_s=trace.degraded_s,
        merged_reconnects=tuple(
            ShortReconnect(s.start_s, s.duration_s, s.start_m) for s in verdict.merged_reconnects
        ),
    )


def not_flown(plan: Plan, *, airframe: str, link_model: str, seed: int) -> Summary:
    """The summary of a run whose plan was not flown (no path, or a path that breaks the
    mission, in seconds along it): a fail, with the outages planned on its path. An outage
    the wind makes endless has no number to give (JSON has no infinity): then none are
    given, and the plan's reason says which one cannot be flown."""
    planned = planned_outages(plan)
    if not all(math.isfinite(o.duration_s) for o in planned):
        planned = ()
    longest = max((o.duration_s for o in planned), default=None)
    return Summary(
        scenario=plan.scenario,
        method=plan.method,
        airframe=airframe,
        link_model=link_model,
        seed=seed,
        feasible=plan.feasible,
        planned_length_m=plan.length_m,
        flown_length_m=0.0,
        flight_status="not-flown",
        flight_reason="the plan has no path" if plan.check is None else "the plan is infeasible",
        duration_s=0.0,
        max_disconnect_s=plan.max_disconnect_s,
        min_reconnect_s=plan.min_reconnect_s,
        planned_longest_outage_s=longest,
        flown_longest_outage_s=0.0,
        flown_longest_outage_m=0.0,
        time_over_limit_s=0.0,
        planned_outages=planned,
        outages=(),
        handover_events=(),
        short_reconnects=(),
        verdict="fail",
        reason=f"not flown: {plan.reason or 'the plan is infeasible'}",
    )


def planned_outages(plan: Plan) -> tuple[PlannedOutage, ...]:
    """The plan's outage runs with their planned durations (the plan's time rule)."""
    if plan.check is None:
        return ()
    return tuple(
        PlannedOutage(o.start_m, o.length_m, d)
        for o, d in zip(plan.check.outages, plan.outage_durations_s(), strict=True)
    )
