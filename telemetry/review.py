"""Review a run from its MCAP log alone: recompute the link verdict from the logged samples.

:func:`review_log` reads the log (a truncated one too), rebuilds the flown track from
``/uav/pose`` and ``/uav/fix``, recomputes outage runs and handovers from ``/link/snr``
with :func:`telemetry.link.measure_samples` (never from ``/link/outage`` or ``/summary``),
judges them against the plan logged on ``/plan``, and sets the log's own ``/summary`` beside
the result when it has one. Nothing here prints.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flightsim.track import TrackBlock
from planning.records import Plan
from scenarios.errors import InputError, TetherError
from scenarios.model import HANDOVER_HYSTERESIS_DB, HANDOVER_TTT_S, Scenario, load_text
from telemetry.link import measure_samples
from telemetry.mcap_log import FLIGHT_METADATA, RUN_METADATA, LogContent, read_log
from telemetry.records import LinkTrace, Verdict
from telemetry.summary import Summary, planned_outages, summarise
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
        }

    @classmethod
    def from_json(cls, obj: object, where: str = "review") -> ReviewReport:
        if not isinstance(obj, dict):
            raise InputError(f"{where}: expected an object, got {type(obj).__name__}")
        try:
            logged = obj["logged_summary"]
            return cls(
                log=str(obj["log"]),
                messages_recovered=int(obj["messages_recovered"]),
                complete=bool(obj["complete"]),
                problem=str(obj["problem"]),
                recomputed=Summary.from_json(obj["recomputed"], f"{where}: recomputed"),
                logged_summary=None
                if logged is None
                else Summary.from_json(logged, f"{where}: logged_summary"),
                disagreements=tuple(str(x) for x in obj["disagreements"]),
            )
        except KeyError as exc:
            raise InputError(f"{where}: {exc.args[0]}: missing") from None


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

    @property
    def complete(self) -> bool:
        return not self.truncated

    def report(self) -> ReviewReport:
        return ReviewReport(
            self.path,
            self.messages_recovered,
            self.complete,
            self.problem,
            self.summary,
            self.logged_summary,
            self.disagreements,
        )

    def to_json(self) -> dict[str, Any]:
        return self.report().to_json()


def review_log(path: str | Path) -> Review:
    """Read and re-measure the log at ``path``.

    Raises :class:`~scenarios.errors.InputError` (one line naming the file) when the file is
    missing, not MCAP, or holds no link samples.
    """
    content = read_log(path)
    return review_content(content)


def review_content(content: LogContent) -> Review:
    p = content.path
    snr_msgs = content.messages.get("/link/snr", [])
    pose_msgs = content.messages.get("/uav/pose", [])
    if not snr_msgs or not pose_msgs:
        how = " (the log was cut before any)" if content.truncated else ""
        raise InputError(f"{p}: no /link/snr and /uav/pose samples: not a Tether run log{how}")
    scenario = _scenario(content)
    plan_msg = content.messages["/plan"][0][1] if content.messages.get("/plan") else None
    plan = None if plan_msg is None else Plan.from_json(plan_msg, f"{p}: /plan")
    # the run's facts, then how its flight ended (written last: absent from a log cut short)
    meta = content.metadata.get(RUN_METADATA, {}) | content.metadata.get(FLIGHT_METADATA, {})

    snr_t = np.array([t for t, _ in snr_msgs], dtype=np.int64)
    pose_t = np.array([t for t, _ in pose_msgs], dtype=np.int64)
    fix_msgs = content.messages.get("/uav/fix", [])
    fix_t = np.array([t for t, _ in fix_msgs], dtype=np.int64)
    times, i_snr, i_pose = np.intersect1d(snr_t, pose_t, assume_unique=False, return_indices=True)
    if not len(times):
        raise InputError(f"{p}: /link/snr and /uav/pose share no sample times")
    snr = np.array([snr_msgs[i][1]["snr_db"] for i in i_snr], dtype=np.float64)
    names = _names(content, scenario, snr.shape[1] if snr.ndim == 2 else 0)
    snr = snr.reshape(len(times), len(names))
    min_snr = float(snr_msgs[0][1]["min_snr_db"])
    pos = np.array(
        [[pose_msgs[i][1]["pose"]["position"][k] for k in "xyz"] for i in i_pose], dtype=np.float64
    )
    t_s = times.astype(np.float64) / 1e9
    lat = np.full(len(times), np.nan)
    lon = np.full(len(times), np.nan)
    alt = np.full(len(times), np.nan)
    if len(fix_t):
        _, j_t, j_fix = np.intersect1d(times, fix_t, return_indices=True)
        lat[j_t] = [fix_msgs[j][1]["latitude"] for j in j_fix]
        lon[j_t] = [fix_msgs[j][1]["longitude"] for j in j_fix]
        alt[j_t] = [fix_msgs[j][1]["altitude"] for j in j_fix]
    if scenario is not None and not np.all(np.isfinite(lat)):
        from telemetry.geo import geodetic

        lat, lon, alt = geodetic(scenario.area, pos)
    track = TrackBlock(0, t_s, pos, lat, lon, alt, np.zeros_like(pos), np.zeros_like(pos))

    model = meta.get("link_model", "logged")
    rule = (
        (scenario.link.handover_hysteresis_db, scenario.link.handover_ttt_s)
        if scenario is not None
        else (HANDOVER_HYSTERESIS_DB, HANDOVER_TTT_S)
    )
    trace = measure_samples(t_s, pos, snr, min_snr, names, model=model, handover=rule)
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
            plan_reason="no /plan message",
        )
    recomputed = summarise(
        verdict,
        trace,
        scenario=meta.get("scenario", scenario.name if scenario else ""),
        method=meta.get("method", plan.method if plan else ""),
        airframe=meta.get("airframe", ""),
        seed=int(meta.get("seed", scenario.seed if scenario else 0)),
        planned=() if plan is None else planned_outages(plan),
    )
    logged = None
    if content.messages.get("/summary"):
        logged = Summary.from_json(content.messages["/summary"][-1][1], f"{p}: /summary")
    return Review(
        path=p,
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
        disagreements=tuple(compare(recomputed, logged)) if logged is not None else (),
    )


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


def _names(content: LogContent, scenario: Scenario | None, k: int) -> tuple[str, ...]:
    raw = content.channel_metadata.get("/link/snr", {}).get("stations")
    if raw:
        try:
            names = json.loads(raw)
            if isinstance(names, list) and len(names) == k:
                return tuple(str(n) for n in names)
        except json.JSONDecodeError:
            pass
    if scenario is not None and len(scenario.stations) == k:
        return tuple(s.name or f"GBS{i + 1}" for i, s in enumerate(scenario.stations))
    return tuple(f"GBS{i + 1}" for i in range(k))


def _meta_float(meta: dict[str, str], key: str) -> float:
    try:
        return float(meta[key])
    except (KeyError, ValueError):
        return 0.0
