"""Review a run from its MCAP log alone: recompute the link verdict from the logged samples.

:func:`review_log` reads the log (a truncated one too), rebuilds the flown track from
``/uav/pose`` and ``/uav/fix``, recomputes outage runs and handovers from ``/link/snr``
with :func:`telemetry.link.measure_samples` (never from ``/link/outage`` or ``/summary``),
judges them against the plan logged on ``/plan``, and sets the log's own ``/summary`` beside
the result when it has one. Nothing here prints.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flightsim.track import TrackBlock
from planning.records import Plan
from scenarios.errors import InputError, TetherError
from scenarios.fields import read_record
from scenarios.model import HANDOVER_HYSTERESIS_DB, HANDOVER_TTT_S, Scenario, load_text
from telemetry.encoding import plan_json_from_message, summary_json_from_message
from telemetry.geo import geodetic
from telemetry.link import measure_samples
from telemetry.mcap_log import FLIGHT_METADATA, RUN_METADATA, LogContent, read_log
from telemetry.modem import OutageRule
from telemetry.records import LinkTrace, Verdict
from telemetry.stream import INTERRUPTED
from telemetry.summary import OutageSummary, Summary, planned_outages, summarise
from telemetry.verdict import judge, judge_plan

#: Review and the run agree when their outage figures differ by at most this (s). The run
#: solves free-space crossings exactly; review interpolates the logged SNR linearly, which on
#: 20 Hz samples moves a crossing by well under a millisecond.
AGREE_TOL_S = 0.01


@dataclass(frozen=True)
class ReviewReport:
    """What ``tether review --json`` prints: the recomputed :class:`Summary` beside the log's
    own ``/summary`` (if it survived) and the figures where they disagree."""

    log: str
    messages_recovered: int
    complete: bool
    problem: str
    recomputed: Summary
    logged_summary: Summary | None
    disagreements: tuple[str, ...]
    skipped: dict[str, int] = field(default_factory=dict)
    incomplete: str = ""

    @property
    def agrees_with_logged_summary(self) -> bool | None:
        return None if self.logged_summary is None else not self.disagreements

    def to_json(self) -> dict[str, Any]:
        return {
            "log": self.log,
            "messages_recovered": self.messages_recovered,
            "complete": self.complete,
            "problem": self.problem,
            "recomputed": self.recomputed.to_json(),
            "logged_summary": None
            if self.logged_summary is None
            else self.logged_summary.to_json(),
            "agrees_with_logged_summary": self.agrees_with_logged_summary,
            "disagreements": list(self.disagreements),
            "skipped": dict(self.skipped),
            "incomplete": self.incomplete,
        }

    @classmethod
    def from_json(cls, obj: object, where: str = "review") -> ReviewReport:
        """Read :meth:`to_json`'s object back (:func:`~scenarios.fields.read_record`)."""
        return read_record(cls, obj, where)


@dataclass(frozen=True)
class Review:
    """A log re-measured. ``summary`` is the recomputed :class:`Summary`; ``logged_summary``
    the log's ``/summary`` message, if it survived and reads as one; ``disagreements`` lists
    the figures where they differ beyond :data:`AGREE_TOL_S`."""

    path: str
    messages_recovered: int
    truncated: bool
    problem: str
    scenario: Scenario | None
    plan: Plan | None
    metadata: dict[str, str]
    track: TrackBlock
    trace: LinkTrace
    verdict: Verdict
    summary: Summary
    logged_summary: Summary | None
    disagreements: tuple[str, ...]
    skipped: dict[str, int] = field(default_factory=dict)
    incomplete: str = ""
    #: reading stopped at damage inside the file (a CRC failure, a flipped byte), not at the
    #: end of a cut one (``truncated`` is set too)
    damaged: bool = False

    @property
    def complete(self) -> bool:
        """The review saw the whole flight (else :attr:`incomplete` says why, and the
        recomputed verdict is a fail)."""
        return not self.incomplete

    def report(self) -> ReviewReport:
        return ReviewReport(
            self.path,
            self.messages_recovered,
            self.complete,
            self.problem,
            self.summary,
            self.logged_summary,
            self.disagreements,
            self.skipped,
            self.incomplete,
        )

    def to_json(self) -> dict[str, Any]:
        return self.report().to_json()


def review_log(path: str | Path) -> Review:
    """Read and re-measure the log at ``path``.

    Raises :class:`~scenarios.errors.InputError` (one line naming the file) when the file is
    missing, not MCAP, or holds no usable link samples.
    """
    return review_content(read_log(path, REVIEW_TOPICS))


#: The topics a review reads (the rest of a log is skipped unread).
REVIEW_TOPICS = ("/link/snr", "/tf", "/uav/pose", "/uav/fix", "/plan", "/summary")


def _finite(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _pose_xyz(msg: Any) -> tuple[float, float, float] | None:
    """The position of a ``/uav/pose`` message: ``foxglove.PoseInFrame`` as protobuf (this
    version's logs) or as JSON (older ones); ``None`` when it is not one."""
    if isinstance(msg, dict):
        pose = msg.get("pose")
        pos = pose.get("position") if isinstance(pose, dict) else None
        if not isinstance(pos, dict):
            return None
        xyz = tuple(pos.get(k) for k in "xyz")
    elif _proto_type(msg) == "foxglove.PoseInFrame" and msg.HasField("pose"):
        p = msg.pose.position
        xyz = (p.x, p.y, p.z)
    else:
        return None
    return xyz if all(_finite(v) for v in xyz) else None  # type: ignore[return-value]


def _tf_xyz(msg: Any) -> tuple[float, float, float] | None:
    """The ``uav`` frame's origin in ``enu`` from a ``/tf`` message (``foxglove.FrameTransforms``,
    this version's logs); ``None`` when it holds no such transform."""
    if _proto_type(msg) != "foxglove.FrameTransforms":
        return None
    for tf in msg.transforms:
        if (tf.parent_frame_id, tf.child_frame_id) == ("enu", "uav"):
            p = tf.translation
            xyz = (p.x, p.y, p.z)
            return xyz if all(math.isfinite(v) for v in xyz) else None
    return None


def _fix_lla(msg: Any) -> tuple[float, float, float] | None:
    if isinstance(msg, dict):
        lla = tuple(msg.get(k) for k in ("latitude", "longitude", "altitude"))
    elif _proto_type(msg) == "foxglove.LocationFix":
        lla = (msg.latitude, msg.longitude, msg.altitude)
    else:
        return None
    return lla if all(_finite(v) for v in lla) else None  # type: ignore[return-value]


def _proto_type(msg: Any) -> str:
    descriptor = getattr(msg, "DESCRIPTOR", None)
    return str(getattr(descriptor, "full_name", ""))


def _snr_row(msg: Any, k: int | None) -> tuple[list[float], float] | None:
    """``(snr_db, min_snr_db)`` of a ``/link/snr`` message with ``k`` stations (any number
    when ``None``); ``None`` when it is not one."""
    if not isinstance(msg, dict):
        return None
    snr, smin = msg.get("snr_db"), msg.get("min_snr_db")
    if not isinstance(snr, list) or not _finite(smin) or (k is not None and len(snr) != k):
        return None
    if not all(_finite(v) for v in snr):
        return None
    return [float(v) for v in snr], float(smin)  # type: ignore[arg-type]


class _Skipped:
    """Messages read but not usable, counted by topic."""

    def __init__(self, undecodable: dict[str, int]) -> None:
        self.counts = dict(undecodable)

    def add(self, topic: str, n: int = 1) -> None:
        if n:
            self.counts[topic] = self.counts.get(topic, 0) + n


def review_content(content: LogContent) -> Review:
    """Re-measure a log read with :func:`~telemetry.mcap_log.read_log`. Every message is
    checked as it is used: one of the wrong shape (another application's ``/uav/pose``, a
    ragged or non-numeric ``snr_db``, a ``/plan`` that is not a plan ...) is skipped and
    counted in :attr:`Review.skipped`. A review that recovered less than the whole flight
    (a cut log, skipped samples, less than the logged summary's duration) fails as
    incomplete, whatever the outages it saw."""
    content = _clock_damage(content)
    skipped = _Skipped({})  # what did not decode is in its place in content.messages
    meta = content.metadata.get(RUN_METADATA, {}) | content.metadata.get(FLIGHT_METADATA, {})
    scenario = _scenario(content)
    names_hint = _names_hint(content, meta, scenario)
    s = _samples(content, None if names_hint is None else len(names_hint), skipped)
    names = names_hint if names_hint is not None and len(names_hint) == s.snr.shape[1] else None
    names = names or tuple(f"GBS{i + 1}" for i in range(s.snr.shape[1]))
    t_s = (s.times - _meta_int(meta, "epoch_ns")).astype(np.float64) / 1e9
    track = _track(content, scenario, s.times, t_s, s.pos, skipped)
    plan, logged = _plan_and_summary(content, skipped)
    trace, verdict, recomputed, gaps = _recompute(content, meta, scenario, plan, s, t_s, names)
    lost = {k: n for k, n in skipped.counts.items() if k in ("/link/snr", s.source)}
    missing = _missing(content, lost, recomputed, logged, meta)
    if gaps:
        holes = ", ".join(f"{a:.2f}-{b:.2f} s" for a, b in gaps)
        missing = "; ".join(
            w for w in (missing, f"no samples in t = {holes} (gaps in the log)") if w
        )
    if missing:
        recomputed = dataclasses.replace(
            recomputed,
            verdict="fail",
            reason=f"incomplete: {missing}; recovered t = {t_s[0]:.1f}-{t_s[-1]:.1f} s "
            f"({len(s.times)} samples): {recomputed.verdict} on that part ({recomputed.reason})",
        )
    recomputed, disagreements = _against_logged(recomputed, logged, trace)
    return Review(
        path=content.path,
        messages_recovered=content.message_count,
        truncated=content.truncated,
        problem=content.problem,
        scenario=scenario,
        plan=plan,
        metadata=dict(meta),
        track=track,
        trace=trace,
        verdict=verdict,
        summary=recomputed,
        logged_summary=logged,
        disagreements=disagreements,
        skipped=dict(sorted(skipped.counts.items())),
        incomplete=missing,
        damaged=content.damaged,
    )


@dataclass(frozen=True)
class _Samples:
    """The link samples a review uses: log ``times`` ``(N,)`` (ns) where ``/link/snr`` and the
    position ``source`` (``/tf`` or ``/uav/pose``) both have a usable message, the stations'
    ``snr`` ``(N, K)`` and ``min_snr_db`` (the run's S_min), the positions ``pos`` ``(N, 3)``."""

    times: NDArray[np.int64]
    snr: NDArray[np.float64]
    min_snr_db: float
    pos: NDArray[np.float64]
    source: str


def _samples(content: LogContent, k: int | None, skipped: _Skipped) -> _Samples:
    """The link samples of the log (``k``: the stations, when the names give them); the
    messages not used are counted in ``skipped``. One line when none is left."""
    snr_rows, bad_times = _snr_rows(content, k, skipped)
    source, poses = _positions(content, skipped, bad_times)
    common = set(snr_rows) & set(poses)
    beyond = {t for t in common if t > _LAST_NS}  # a damaged time: past any clock's reach
    if beyond:
        skipped.add("/link/snr", len(beyond))
        skipped.add(source, len(beyond))
        bad_times |= beyond
    times = np.array(sorted(common - beyond), dtype=np.int64)
    # a sample with no partner at its time (unless the partner was skipped: counted once)
    skipped.add("/link/snr", len(set(snr_rows) - set(poses) - bad_times))
    skipped.add(source, len(set(poses) - set(snr_rows) - bad_times))
    if not len(times):
        raise _no_samples(content, source, skipped)
    min_snr = snr_rows[int(times[0])][1]
    if len({snr_rows[t][1] for t in times.tolist()}) > 1:
        # S_min is the run's: messages disagreeing with the first are bad
        bad_t = [t for t in times.tolist() if snr_rows[t][1] != min_snr]
        skipped.add("/link/snr", len(bad_t))
        times = np.setdiff1d(times, np.array(bad_t, dtype=np.int64))
    k = len(snr_rows[int(times[0])][0])
    snr = np.array([snr_rows[t][0] for t in times.tolist()], dtype=np.float64)
    pos = np.array([poses[t] for t in times.tolist()], dtype=np.float64)
    return _Samples(times, snr.reshape(len(times), k), min_snr, pos, source)


def _snr_rows(
    content: LogContent, k: int | None, skipped: _Skipped
) -> tuple[dict[int, tuple[list[float], float]], set[int]]:
    """``/link/snr``'s usable rows by log time, and the times of those skipped (their
    partner is not counted again). The station count is ``k`` (or the first good
    message's)."""
    rows: dict[int, tuple[list[float], float]] = {}
    bad_times: set[int] = set()
    for t, msg in content.messages.get("/link/snr", []):
        row = _snr_row(msg, k)
        if row is None or t in rows:
            skipped.add("/link/snr")
            bad_times.add(t)
            continue
        k = len(row[0])
        rows[t] = row
    return rows, bad_times


def _positions(
    content: LogContent, skipped: _Skipped, bad_times: set[int]
) -> tuple[str, dict[int, tuple[float, float, float]]]:
    """The position source (``/tf`` at every sample in this version's logs, ``/uav/pose`` in
    older ones) and its positions by log time; the times of the source's skipped messages
    join ``bad_times``."""
    source = "/tf" if content.messages.get("/tf") else "/uav/pose"
    poses: dict[int, tuple[float, float, float]] = {}
    for topic, read in (("/tf", _tf_xyz), ("/uav/pose", _pose_xyz)):
        seen: set[int] = set()
        for t, msg in content.messages.get(topic, []):
            xyz = read(msg)
            if xyz is None or t in seen:
                skipped.add(topic)
                if topic == source:
                    bad_times.add(t)
                continue
            seen.add(t)
            if topic == source:
                poses[t] = xyz
    return source, poses


def _no_samples(content: LogContent, source: str, skipped: _Skipped) -> InputError:
    how = (
        f" (the log is damaged before any: {content.problem})"
        if content.damaged
        else " (the log was cut before any)"
        if content.truncated
        else ""
    )
    bad = f"; {_skip_text(skipped.counts)} skipped" if skipped.counts else ""
    return InputError(
        f"{content.path}: no usable /link/snr and {source} samples at the same times: "
        f"not a Tether run log{how}{bad}"
    )


def _track(
    content: LogContent,
    scenario: Scenario | None,
    times: NDArray[np.int64],
    t_s: NDArray[np.float64],
    pos: NDArray[np.float64],
    skipped: _Skipped,
) -> TrackBlock:
    """The flown track at the samples: the positions, and the geodetic ones from
    ``/uav/fix`` at the same times (computed from the scenario's area where a sample has
    none)."""
    lat = np.full(len(times), np.nan)
    lon = np.full(len(times), np.nan)
    alt = np.full(len(times), np.nan)
    index = {t: i for i, t in enumerate(times.tolist())}
    for t, msg in content.messages.get("/uav/fix", []):
        lla = _fix_lla(msg)
        if lla is None:
            skipped.add("/uav/fix")
        elif t in index:
            lat[index[t]], lon[index[t]], alt[index[t]] = lla
    if scenario is not None and not np.all(np.isfinite(lat)):
        lat, lon, alt = geodetic(scenario.area, pos)
    n = len(t_s)
    nan = np.full(n, np.nan)
    return TrackBlock(
        0, t_s, pos, lat, lon, alt, np.zeros_like(pos), np.zeros_like(pos), nan,
        np.zeros(n, dtype=np.int64), nan, np.full_like(pos, np.nan), np.full((n, 3, 3), np.nan),
        np.zeros(0), np.zeros((0, 3)),
    )  # fmt: skip


def _plan_and_summary(content: LogContent, skipped: _Skipped) -> tuple[Plan | None, Summary | None]:
    """The first ``/plan`` and the last ``/summary`` that read as one (the rest skipped)."""
    p = content.path
    plan = None
    for _, msg in content.messages.get("/plan", [])[:1]:
        try:
            plan = Plan.from_json(plan_json_from_message(msg), f"{p}: /plan")
        except InputError:
            skipped.add("/plan")
    skipped.add("/plan", max(0, len(content.messages.get("/plan", [])) - 1))
    logged = None
    for _, msg in content.messages.get("/summary", [])[-1:]:
        try:
            logged = Summary.from_json(summary_json_from_message(msg), f"{p}: /summary")
        except InputError:
            skipped.add("/summary")
    return plan, logged


def _recompute(
    content: LogContent,
    meta: dict[str, str],
    scenario: Scenario | None,
    plan: Plan | None,
    s: _Samples,
    t_s: NDArray[np.float64],
    names: tuple[str, ...],
) -> tuple[LinkTrace, Verdict, Summary, list[tuple[float, float]]]:
    """The link measured from the samples with the run's rules (handover, outage definition,
    L3 filter), its outages cut at the gaps in the samples, judged against ``plan`` (the
    log's limits without one): the trace, the verdict, the summary and the gaps."""
    rule = (
        (scenario.link.handover_hysteresis_db, scenario.link.handover_ttt_s)
        if scenario is not None
        else (HANDOVER_HYSTERESIS_DB, HANDOVER_TTT_S)
    )
    outage, l3_k = _outage_rule(meta, scenario)
    sinr = _logged_array(content, "sinr_db", s.times, s.snr.shape)
    trace = measure_samples(
        t_s, s.pos, s.snr, s.min_snr_db, names, model=meta.get("link_model", "logged"),
        handover=rule, rule=outage, sinr_db=sinr, l3_filter_k=l3_k,
    )  # fmt: skip
    # a log written from another tool's flight log (airframe "log:...") has that flight's
    # own fix times, irregular, and its gaps are the flight's, reported by that review; a
    # log Tether flew records at a fixed rate, so a longer step is a hole in the log
    foreign = str(meta.get("airframe", "")).startswith(FOREIGN_AIRFRAME_PREFIX)
    gaps = [] if foreign else sample_gaps(t_s, _sample_interval_s(t_s))
    trace = without_gaps(trace, gaps)
    status, reason = meta.get("flight_status", "unknown"), meta.get("flight_reason", "")
    if plan is not None:
        verdict = judge_plan(plan, status, reason, trace)
    else:
        verdict = judge(
            trace,
            max_disconnect_s=_meta_float(meta, "max_disconnect_s"),
            min_reconnect_s=_meta_float(meta, "min_reconnect_s"),
            planned_feasible=False,
            planned_length_m=None,
            planned_longest_outage_s=None,
            flight_status=status,
            flight_reason=reason,
            plan_reason="no readable /plan message",
        )
    recomputed = summarise(
        verdict,
        trace,
        scenario=meta.get("scenario", scenario.name if scenario else ""),
        method=meta.get("method", plan.method if plan else ""),
        airframe=meta.get("airframe", ""),
        seed=_meta_int(meta, "seed", scenario.seed if scenario else 0),
        planned=() if plan is None else planned_outages(plan),
    )
    return trace, verdict, recomputed, gaps


def _against_logged(
    recomputed: Summary, logged: Summary | None, trace: LinkTrace
) -> tuple[Summary, tuple[str, ...]]:
    """The figures where the log's own ``/summary`` disagrees with the recomputation; a
    disagreement fails a passing verdict (the log is not consistent). A ``/summary`` written
    under the strict reading of tau_min (:func:`judged_strictly`) is compared on the link's
    own outages (``trace``, the runs it judged) and its verdict word is not compared; the
    recomputed reason says what it said."""
    if logged is not None and judged_strictly(recomputed, logged):
        strict = dataclasses.replace(
            recomputed,
            verdict=logged.verdict,
            outages=tuple(
                read_record(OutageSummary, o.to_json(recomputed.max_disconnect_s), "outage")
                for o in trace.outages
            ),
            flown_longest_outage_s=trace.longest_outage_s,
        )
        disagreements = tuple(compare(strict, logged))
        n = len(logged.short_reconnects)
        recomputed = dataclasses.replace(
            recomputed,
            reason=f"{recomputed.reason}; the log's /summary, judged under the strict "
            f"reading of tau_min, says {logged.verdict} on {n} reconnection(s) shorter than "
            f"{logged.min_reconnect_s:g} s",
        )
    else:
        disagreements = tuple(compare(recomputed, logged)) if logged is not None else ()
    if disagreements and recomputed.verdict == "pass":
        recomputed = dataclasses.replace(
            recomputed,
            verdict="fail",
            reason="the log's /summary disagrees with the recomputation from its samples ("
            + "; ".join(disagreements)
            + f"): the log is not consistent; recomputed: {recomputed.reason}",
        )
    return recomputed, disagreements


def judged_strictly(recomputed: Summary, logged: Summary) -> bool:
    """Whether the log's ``/summary`` was judged under the strict reading of tau_min (written
    before the merged one, ``docs/problem.md``): it lists short reconnections and merged
    none, where the recomputation merged some. A ``/summary`` of this version lists a short
    reconnection only beside a hole in the samples, which a flight's own record has not."""
    return (
        bool(logged.short_reconnects)
        and not logged.merged_reconnects
        and bool(recomputed.merged_reconnects)
    )


#: The last log time a sample may have (ns since 1970: the year 2262, what an int64 holds);
#: a later one (2**64 - 1 in a damaged log) is skipped as a bad sample and makes the log
#: damaged (:func:`_clock_damage`).
_LAST_NS = 2**63 - 1


def _clock_damage(content: LogContent) -> LogContent:
    """``content``, marked damaged (and so cut short: ``truncated``) when a message it read
    has a log time past :data:`_LAST_NS`, which no clock of a flight reaches: the file is
    damaged there, and the review is of what could be read around it."""
    bad = [(t, topic) for topic, rows in content.messages.items() for t, _ in rows if t > _LAST_NS]
    if not bad:
        return content
    t, topic = min(bad)
    what = (
        f"{len(bad)} message(s) at a log time past the year 2262 (first on {topic}: "
        f"{t} ns), skipped"
    )
    problem = "; ".join(x for x in (content.problem, what) if x)
    return dataclasses.replace(content, truncated=True, damaged=True, problem=problem)


#: A gap is a step between two samples longer than this many sample intervals.
GAP_FACTOR = 1.5
#: The airframe of a log written from another tool's flight log (``log:<format>``).
FOREIGN_AIRFRAME_PREFIX = "log:"


def _sample_interval_s(t_s: np.ndarray) -> float:
    """The interval the log's samples come at (s): the median step of ``t_s`` (a flight
    records at a fixed rate, plus a sample on a waypoint or where it ended, which are closer;
    the log's own rate, whatever version wrote it)."""
    steps = np.diff(t_s)
    return float(np.median(steps)) if len(steps) else math.inf


def sample_gaps(t_s: np.ndarray, interval_s: float) -> list[tuple[float, float]]:
    """The holes in ``t_s`` ``(N,)``: ``(t_a, t_b)`` for every step between consecutive
    samples longer than :data:`GAP_FACTOR` sample intervals, and before the first sample when
    it comes that long after 0 (a flight's clock starts at its first sample)."""
    limit = GAP_FACTOR * interval_s + 1e-9
    t = np.asarray(t_s, dtype=np.float64)
    if not len(t):
        return []
    gaps = [(0.0, float(t[0]))] if t[0] > limit else []
    steps = np.diff(t)
    for i in np.flatnonzero(steps > limit).tolist():
        gaps.append((float(t[i]), float(t[i + 1])))
    return gaps


def without_gaps(trace: LinkTrace, gaps: list[tuple[float, float]]) -> LinkTrace:
    """``trace`` with its outages cut where they cross a gap in the samples: nothing is known
    between the samples on either side, so an outage is what the samples show on each side
    (a piece shorter than nothing, at a gap's edge, is dropped); the stretches stay."""
    if not gaps:
        return trace
    out = []
    for o in trace.outages:
        pieces = [(o.start_s, o.end_s)]
        for a, b in gaps:
            nxt = []
            for s, e in pieces:
                if e <= a or s >= b:
                    nxt.append((s, e))
                    continue
                nxt += [(s, min(e, a)), (max(s, b), e)]
            pieces = [(s, e) for s, e in nxt if e > s]
        for s, e in pieces:
            out.append(
                dataclasses.replace(
                    o,
                    start_s=s,
                    end_s=e,
                    start_m=_arclength(trace, s),
                    end_m=_arclength(trace, e),
                    at_start=o.at_start and s == o.start_s,
                    at_finish=o.at_finish and e == o.end_s,
                )
            )
    return dataclasses.replace(trace, outages=tuple(out))


def _arclength(trace: LinkTrace, t: float) -> float:
    return float(np.interp(t, trace.t_s, trace.s_m))


def _skip_text(counts: dict[str, int]) -> str:
    return ", ".join(f"{n} on {topic}" for topic, n in sorted(counts.items()))


def _missing(
    content: LogContent,
    lost: dict[str, int],
    recomputed: Summary,
    logged: Summary | None,
    meta: dict[str, str],
) -> str:
    """Why the review saw less than the whole flight (empty when it saw all of it); ``lost``:
    the samples skipped, by topic; ``meta``: the log's metadata (a run stopped before its end
    says so in ``tether.flight``)."""
    why = []
    if meta.get("flight_status") == INTERRUPTED:
        why.append(meta.get("flight_reason") or "the run was interrupted")
    if content.damaged:
        why.append(f"the log is damaged ({content.problem}); read up to the damage")
    elif content.truncated:
        why.append(f"the log is cut ({content.problem or 'no footer'})")
    if lost:
        why.append(f"samples skipped ({_skip_text(lost)})")
    if logged is not None and recomputed.duration_s < logged.duration_s - AGREE_TOL_S:
        why.append(
            f"the samples cover {recomputed.duration_s:.2f} s of the "
            f"{logged.duration_s:.2f} s the log's /summary gives"
        )
    if FLIGHT_METADATA not in content.metadata and not content.truncated:
        # a whole file without the record written last: its writer never finished the flight
        why.append(f"no {FLIGHT_METADATA} record (the flight's end is unknown)")
    return "; ".join(why)


def compare(recomputed: Summary, logged: Summary) -> list[str]:
    """Figures where a recomputed summary and a logged one differ (beyond the tolerance)."""
    out: list[str] = []
    for key in ("verdict", "handovers", "flight_status"):
        x, y = getattr(recomputed, key), getattr(logged, key)
        if x != y:
            out.append(f"{key}: recomputed {x!r}, logged {y!r}")
    a, b = recomputed.outages, logged.outages
    if len(a) != len(b):
        out.append(f"outages: recomputed {len(a)}, logged {len(b)}")
    else:
        for i, (o, q) in enumerate(zip(a, b, strict=True)):
            for k in ("start_s", "duration_s"):
                u, v = getattr(o, k), getattr(q, k)
                if abs(u - v) > AGREE_TOL_S:
                    out.append(f"outage {i + 1} {k}: recomputed {u:.3f}, logged {v:.3f}")
    x, y = recomputed.flown_longest_outage_s, logged.flown_longest_outage_s
    if abs(x - y) > AGREE_TOL_S:
        out.append(f"flown_longest_outage_s: recomputed {x:.3f}, logged {y:.3f}")
    return out


def _scenario(content: LogContent) -> Scenario | None:
    if not content.scenario_text:
        return None
    try:
        return load_text(content.scenario_text, f"{content.path}:scenario.toml")
    except TetherError:
        return None


def _names_hint(
    content: LogContent, meta: dict[str, str], scenario: Scenario | None
) -> tuple[str, ...] | None:
    """The station names: the run's metadata (this version), the ``/link/snr`` channel's
    metadata (older logs), else the scenario's stations."""
    for raw in (
        meta.get("stations"),
        content.channel_metadata.get("/link/snr", {}).get("stations"),
    ):
        if raw:
            try:
                names = json.loads(raw)
            except json.JSONDecodeError:
                continue
            if isinstance(names, list):
                return tuple(str(n) for n in names)
    if scenario is not None:
        return tuple(s.name or f"GBS{i + 1}" for i, s in enumerate(scenario.stations))
    return None


def _outage_rule(meta: dict[str, str], scenario: Scenario | None) -> tuple[OutageRule, int]:
    """The outage definition and L3 filter the run measured with: its log's record (a log
    without one predates them: the paper's threshold, no filter), or its scenario's where
    the record is unreadable."""
    if "outage_rule" not in meta:
        return OutageRule(), 0
    rule = OutageRule.from_link(scenario.link) if scenario is not None else OutageRule()
    k = scenario.link.l3_filter_k if scenario is not None else 0
    with contextlib.suppress(ValueError, KeyError, TypeError):
        rule = OutageRule.from_record(meta["outage_rule"])
    with contextlib.suppress(ValueError, KeyError):
        k = int(meta["l3_filter_k"])
    return rule, k


def _logged_array(
    content: LogContent, key: str, times: NDArray[np.int64], shape: tuple[int, ...]
) -> NDArray[np.float64] | None:
    """``key`` (an array per station) of the ``/link/snr`` messages at ``times``, or ``None``
    unless every one of them holds a finite one of the right length."""
    rows: dict[int, list[float]] = {}
    for t, msg in content.messages.get("/link/snr", []):
        v = msg.get(key) if isinstance(msg, dict) else None
        if isinstance(v, list) and len(v) == shape[1] and all(_finite(x) for x in v):
            rows[t] = [float(x) for x in v]
    if not all(t in rows for t in times.tolist()):
        return None
    return np.array([rows[t] for t in times.tolist()], dtype=np.float64).reshape(shape)


def _meta_int(meta: dict[str, str], key: str, default: int = 0) -> int:
    try:
        return int(meta[key])
    except (KeyError, ValueError):
        return default


def _meta_float(meta: dict[str, str], key: str) -> float:
    try:
        return float(meta[key])
    except (KeyError, ValueError):
        return 0.0
