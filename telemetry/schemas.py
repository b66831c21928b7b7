"""JSON schemas of the log's project channels (encoding ``jsonschema``, messages ``json``).

The Foxglove channels (``/uav/*``, ``/tf``, ``/scene/*``, ``/events``, ``/map``) are written
with the Foxglove SDK's typed channels and carry the SDK's own protobuf schemas; nothing here
describes them. Tether's own channels (``tether.*`` names) are described here, in the subset
of JSON Schema that Foxglove's and Lichtblick's parser accepts (``parseJsonSchema.ts`` in
their ``mcap-support`` package): every object has ``properties``, each field has one
``type`` (no unions, no ``null``: a value that may be missing is left out of the message),
arrays have typed items that are scalars or objects (never arrays), and every field carries
a ``description`` with its unit. ``tests/telemetry/viewer_rules.py`` applies those rules to
every schema a run's log embeds.

Times: a message's log time is its time on the mission clock (``[mission] start_time`` plus
the simulation time); the per-sample channels carry the simulation time itself as ``t_s``
(s), ``/link/outage`` its times on the mission clock as ``{sec, nsec}`` too.
"""

from __future__ import annotations

from typing import Any

Schema = dict[str, Any]


def number(description: str, **extra: Any) -> Schema:
    return {"type": "number", "description": description, **extra}


def integer(description: str, minimum: int | None = None) -> Schema:
    out: Schema = {"type": "integer", "description": description}
    if minimum is not None:
        out["minimum"] = minimum
    return out


def boolean(description: str) -> Schema:
    return {"type": "boolean", "description": description}


def string(description: str, **extra: Any) -> Schema:
    return {"type": "string", "description": description, **extra}


def obj(
    description: str,
    props: dict[str, Schema],
    required: list[str] | None = None,
    title: str | None = None,
) -> Schema:
    """An object; ``required``: all properties unless given."""
    out: Schema = {
        "type": "object",
        "description": description,
        "properties": props,
        "required": list(props) if required is None else required,
    }
    return out if title is None else {"title": title, **out}


def array(description: str, items: Schema) -> Schema:
    return {"type": "array", "description": description, "items": items}


def time(description: str) -> Schema:
    return obj(
        description,
        {
            "sec": integer("whole seconds since the Unix epoch (s)", 0),
            "nsec": {
                "type": "integer",
                "description": "nanoseconds past sec (ns)",
                "minimum": 0,
                "maximum": 999_999_999,
            },
        },
    )


TIMESTAMP = time("message time on the mission clock: [mission] start_time + t_s")
T_S = number("simulation time since the flight's first sample (s)")

LINK_SNR = obj(
    "SNR to every station at one sample of the flown track",
    {
        "t_s": T_S,
        "snr_db": array(
            "SNR to each station, in the order of the channel metadata 'stations' (dB)",
            number("SNR to one station (dB)"),
        ),
        "best_station": integer("index of the strongest station, -1 when there is none", -1),
        "best_snr_db": number("SNR of the strongest station (dB); absent when there is none"),
        "min_snr_db": number("S_min: the SNR needed to be connected (dB)"),
        "sinr_db": array(
            "SINR to each station with the others interfering at [link] load: what the link is "
            "judged on (dB; absent at load 0, where it is snr_db)",
            number("SINR to one station (dB)"),
        ),
        "rsrp_dbm": array(
            "reference-signal received power of each station (dBm per resource element)",
            number("RSRP of one station (dBm)"),
        ),
    },
    required=["t_s", "snr_db", "best_station", "min_snr_db"],
    title="tether.LinkSnr",
)
LINK_STATE = obj(
    "the link at one sample: connected or not, the serving station, the current outage",
    {
        "t_s": T_S,
        "connected": boolean("some station's SNR is at least S_min"),
        "serving_station": integer("index of the serving station, -1 in an outage", -1),
        "serving_name": string("name of the serving station, empty in an outage"),
        "outage_s": number("time spent in the current outage so far, 0 when connected (s)"),
        "max_disconnect_s": number("tau_max: the longest outage allowed (s)"),
        "s_m": number("horizontal distance flown since the start (m)"),
        "link_state": string(
            "the radio link monitoring state (TS 36.331 5.3.11): in-sync, out-of-sync "
            "indications counting to N310, T310 running, radio link failure, re-establishing; "
            "under the threshold definition in-sync or failure",
            enum=["in-sync", "out-of-sync", "t310", "failure", "reestablishing"],
        ),
    },
    title="tether.LinkState",
)
_OUTAGE_PROPS: dict[str, Schema] = {
    "start_s": number("simulation time the outage began (s)"),
    "end_s": number("simulation time it ended (s)"),
    "duration_s": number("its duration (s)"),
    "start_m": number("distance flown when it began (m)"),
    "length_m": number("distance flown during it (m)"),
    "at_start": boolean("it began at the flight's first sample"),
    "at_finish": boolean("it lasted to the flight's last sample"),
    "over_limit": boolean("longer than tau_max"),
}
LINK_OUTAGE = obj(
    "one outage run of the flown track, logged at its end",
    {
        "timestamp": TIMESTAMP,
        "start": time("when it began, on the mission clock"),
        "end": time("when it ended, on the mission clock"),
        **_OUTAGE_PROPS,
    },
    title="tether.LinkOutage",
)
FLIGHT_STATE = obj(
    "the flown state at one sample (at the GNSS rate), for judging the flight",
    {
        "t_s": T_S,
        "altitude_m": number("height above the area's ground (m); H is planned"),
        "airspeed_mps": number(
            "true airspeed, the speed relative to the air mass (m/s); absent where the log "
            "has none (a real flight's log reviewed)"
        ),
        "ground_speed_mps": number("horizontal speed over the ground (m/s)"),
        "climb_mps": number("vertical speed, up positive (m/s)"),
        "roll_deg": number("roll, right wing down positive (deg)"),
        "pitch_deg": number("pitch, nose up positive (deg)"),
        "heading_deg": number("true heading, clockwise from north, 0-360 (deg)"),
        "cross_track_m": number(
            "signed distance from the active leg's line, positive to its right (m)"
        ),
        "active_leg": integer(
            "the plan's leg guidance was flying, from 0 (leg i joins waypoints i and i + 1)", 0
        ),
    },
    required=[
        "t_s",
        "altitude_m",
        "ground_speed_mps",
        "climb_mps",
        "roll_deg",
        "pitch_deg",
        "heading_deg",
        "cross_track_m",
        "active_leg",
    ],
    title="tether.FlightState",
)
PLAN = obj(
    "the plan as tether plan --json prints it; waypoints as objects, stats as name/value rows",
    {
        "scenario": string("the scenario's name"),
        "method": string("the planning method"),
        "feasible": boolean("the plan keeps every outage within tau_max"),
        "length_m": number("path length (m); absent when there is no path"),
        "longest_outage_m": number("longest planned outage (m); absent when there is no path"),
        "max_disconnect_s": number("tau_max (s)"),
        "min_reconnect_s": number("tau_min (s)"),
        "speed_mps": number("planned speed V (m/s)"),
        "speed_is": string(
            "what V is: the airspeed a fixed-wing holds, or the ground speed",
            enum=["airspeed", "ground speed"],
        ),
        "wind_mps": array(
            "the forecast wind the seconds assume, [east, north] (m/s)", number("m/s")
        ),
        "max_airspeed_mps": number(
            "with V the ground speed, the most airspeed holding it may take (m/s); optional"
        ),
        "longest_outage_s": number("longest planned outage (s), timed in the forecast wind"),
        "waypoints": array(
            "the path's vertices in the area's east/north frame",
            obj(
                "a waypoint",
                {
                    "x_m": number("east of the area's south-west corner (m)"),
                    "y_m": number("north of the area's south-west corner (m)"),
                },
            ),
        ),
        "outages": array(
            "planned outage runs along the path",
            obj(
                "a planned outage run",
                {
                    "start_m": number("distance along the path where it begins (m)"),
                    "length_m": number("its length (m)"),
                    "duration_s": number("its duration in the forecast wind (s)"),
                },
            ),
        ),
        "grazing_m": array(
            "distances along the path of grazing contacts (m)", number("a grazing contact (m)")
        ),
        "plan_time_s": number("time the planner took (s)"),
        "reason": string("why the plan is infeasible, or empty"),
        "stats": array(
            "the planner's statistics",
            obj(
                "one statistic",
                {
                    "name": string("the statistic's name"),
                    "value_json": string("its value as JSON text (units in the name)"),
                },
            ),
        ),
        "min_feasible_disconnect_s": number("the smallest tau_max with a path (s); optional"),
        "inside_area": boolean("the path stays in the area; written only when false"),
    },
    required=[
        "scenario",
        "method",
        "feasible",
        "max_disconnect_s",
        "min_reconnect_s",
        "speed_mps",
        "waypoints",
        "outages",
        "grazing_m",
        "plan_time_s",
        "reason",
        "stats",
    ],
    title="tether.Plan",
)
_SHORT_RECONNECT = obj(
    "a reconnection shorter than tau_min",
    {
        "start_s": number("simulation time it began (s)"),
        "duration_s": number("its duration (s)"),
        "start_m": number("distance flown when it began (m)"),
    },
)
_SUMMARY_PROPS: dict[str, Schema] = {
    "scenario": string("the scenario's name"),
    "method": string("the planning method"),
    "airframe": string("the flyer"),
    "link_model": string("the link model measured with"),
    "seed": integer("the scenario's seed"),
    "feasible": boolean("the plan was feasible"),
    "planned_length_m": number("planned path length (m); absent without a path"),
    "flown_length_m": number("horizontal length flown (m)"),
    "flight_status": string("how the flight ended"),
    "flight_reason": string("why, when it did not complete"),
    "duration_s": number("flight duration (s)"),
    "max_disconnect_s": number("tau_max (s)"),
    "min_reconnect_s": number("tau_min (s)"),
    "planned_longest_outage_s": number("longest planned outage (s); absent without a path"),
    "flown_longest_outage_s": number("longest flown outage (s)"),
    "flown_longest_outage_m": number("its length (m)"),
    "time_over_limit_s": number("total outage time beyond tau_max (s)"),
    "planned_outages": array(
        "planned outage runs",
        obj(
            "a planned outage run",
            {
                "start_m": number("distance along the path where it begins (m)"),
                "length_m": number("its length (m)"),
                "duration_s": number("its duration at the planned speed (s)"),
            },
        ),
    ),
    "outages": array(
        "flown outage runs as judged (joined across reconnections shorter than tau_min)",
        obj("a flown outage run", dict(_OUTAGE_PROPS)),
    ),
    "handovers": integer("number of handovers", 0),
    "handover_events": array(
        "changes of serving station",
        obj(
            "a handover",
            {
                "t_s": number("simulation time (s)"),
                "s_m": number("distance flown (m)"),
                "from": string("the station handed over from"),
                "to": string("the station handed over to"),
            },
        ),
    ),
    "short_reconnects": array(
        "reconnections shorter than tau_min that break the rule: no outage recorded on one "
        "side of them (a hole in a reviewed log's samples)",
        _SHORT_RECONNECT,
    ),
    "verdict": string("pass or fail", enum=["pass", "fail"]),
    "reason": string("why the run failed, or a sum-up of the pass"),
    "outage_definition": string(
        "how outages were declared ([link] outage)", enum=["threshold", "modem"]
    ),
    "degraded_s": number(
        "time below S_min that the outage definition did not count as an outage (s)"
    ),
    "merged_reconnects": array(
        "reconnections shorter than tau_min, each joined with the outages on either side "
        "into one outage (the merged reading of tau_min)",
        _SHORT_RECONNECT,
    ),
}
#: Summary figures that may have no value: left out of ``/summary`` then.
NULLABLE_SUMMARY = ("planned_length_m", "planned_longest_outage_s")
SUMMARY = obj(
    "the verdict on the run (summary.json; a figure without a value is left out)",
    _SUMMARY_PROPS,
    required=[k for k in _SUMMARY_PROPS if k not in NULLABLE_SUMMARY],
    title="tether.Summary",
)


LINK_MEASURED = obj(
    "link quality a reviewed flight log measured, beside the predicted /link/snr",
    {
        "t_s": T_S,
        "value": number("the measured value, in unit"),
        "quantity": string("what was measured (e.g. radio RSSI, cellular signal quality)"),
        "unit": string("dB, dBm, or empty for the radio's own scale"),
        "source": string("the log's message and field"),
    },
    title="tether.LinkMeasured",
)

#: Project topic -> schema (JSON channels).
JSON_CHANNELS: dict[str, Schema] = {
    "/plan": PLAN,
    "/link/snr": LINK_SNR,
    "/link/state": LINK_STATE,
    "/link/outage": LINK_OUTAGE,
    "/flight/state": FLIGHT_STATE,
    "/summary": SUMMARY,
    "/link/measured": LINK_MEASURED,
}
