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
from scenarios.errors import InputError, TetherError
from scenarios.model import HANDOVER_HYSTERESIS_DB, HANDOVER_TTT_S, Scenario, load_text
from telemetry.link import measure_samples
from telemetry.mcap_log import FLIGHT_METADATA, RUN_METADATA, LogContent, read_log
from telemetry.records import LinkTrace, Verdict
from telemetry.verdict import judge, summary

#: Review and the run agree when their outage figures differ by at most this (s). The run
#: solves free-space crossings exactly; review interpolates the logged SNR linearly, which on
#: 20 Hz samples moves a crossing by well under a millisecond.
AGREE_TOL_S = 0.01


@dataclass(frozen=True)
class Review:
    """A log re-measured. ``summary`` is the recomputed summary (same keys as
    ``summary.json``); ``logged_summary`` the log's ``/summary`` message, if it survived;
    ``disagreements`` lists the figures where they differ beyond :data:`AGREE_TOL_S`."""

    path: str
    messages_recovered: int
    truncated: bool
    problem: str
    scenario: Scenario | None
    plan: dict[str, Any] | None
    metadata: dict[str, str]
    track: TrackBlock
    trace: LinkTrace
    verdict: Verdict
    summary: dict[str, Any]
    logged_summary: dict[str, Any] | None
    disagreements: tuple[str, ...]

    @property
    def complete(self) -> bool:
        return not self.truncated

    def to_json(self) -> dict[str, Any]:
        return {
            "log": self.path,
            "messages_recovered": self.messages_recovered,
            "complete": self.complete,
            "problem": self.problem,
            "recomputed": self.summary,
            "logged_summary": self.logged_summary,
            "agrees_with_logged_summary": (
                None if self.logged_summary is None else not self.disagreements
            ),
            "disagreements": list(self.disagreements),
        }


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
    plan = content.messages["/plan"][0][1] if content.messages.get("/plan") else None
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
    speed = float(plan["speed_mps"]) if plan else (scenario.uav.speed_mps if scenario else 1.0)
    max_s = float(plan["max_disconnect_s"]) if plan else _meta_float(meta, "max_disconnect_s")
    min_s = float(plan["min_reconnect_s"]) if plan else _meta_float(meta, "min_reconnect_s")
    planned_len = plan.get("length_m") if plan else None
    planned_out = plan.get("longest_outage_m") if plan else None
    verdict = judge(
        trace,
        max_disconnect_s=max_s,
        min_reconnect_s=min_s,
        planned_feasible=bool(plan["feasible"]) if plan else False,
        planned_length_m=planned_len,
        planned_longest_outage_s=_planned_longest_s(plan, planned_out, speed),
        flight_status=meta.get("flight_status", "unknown"),
        flight_reason=meta.get("flight_reason", ""),
        plan_reason=str(plan.get("reason", "")) if plan else "no /plan message",
    )
    planned_outages = (
        [
            {
                "start_m": o["start_m"],
                "length_m": o["length_m"],
                "duration_s": o["length_m"] / speed,
            }
            for o in plan.get("outages", [])
        ]
        if plan
        else []
    )
    recomputed = summary(
        verdict,
        trace,
        scenario=meta.get("scenario", scenario.name if scenario else ""),
        method=meta.get("method", plan.get("method", "") if plan else ""),
        airframe=meta.get("airframe", ""),
        seed=int(meta.get("seed", scenario.seed if scenario else 0)),
        planned_outages=planned_outages,
    )
    logged = content.messages["/summary"][-1][1] if content.messages.get("/summary") else None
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


def compare(recomputed: dict[str, Any], logged: dict[str, Any]) -> list[str]:
    """Figures where a recomputed summary and a logged one differ (beyond the tolerance)."""
    out: list[str] = []
    for key in ("verdict", "handovers", "flight_status"):
        if recomputed.get(key) != logged.get(key):
            out.append(f"{key}: recomputed {recomputed.get(key)!r}, logged {logged.get(key)!r}")
    a, b = recomputed.get("outages", []), logged.get("outages", [])
    if len(a) != len(b):
        out.append(f"outages: recomputed {len(a)}, logged {len(b)}")
    else:
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            for k in ("start_s", "duration_s"):
                if abs(float(x[k]) - float(y[k])) > AGREE_TOL_S:
                    out.append(f"outage {i + 1} {k}: recomputed {x[k]:.3f}, logged {y[k]:.3f}")
    x, y = recomputed.get("flown_longest_outage_s"), logged.get("flown_longest_outage_s")
    if x is not None and y is not None and abs(float(x) - float(y)) > AGREE_TOL_S:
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


def _planned_longest_s(plan: dict[str, Any] | None, longest_m: Any, speed: float) -> float | None:
    """The plan's longest outage in seconds: as it timed it (wind, what ``V`` is), or, from
    a log written before plans carried seconds, its length at ``V``."""
    if plan and plan.get("longest_outage_s") is not None:
        return float(plan["longest_outage_s"])
    return None if longest_m is None else float(longest_m) / speed
