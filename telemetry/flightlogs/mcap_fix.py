"""Tracks from MCAP files of other tools: ``foxglove.LocationFix`` (protobuf or JSON) or
``sensor_msgs/msg/NavSatFix`` (ROS 2, CDR), on any topic or the one ``--topic`` names.

The MCAP records come through the ``mcap`` library's stream reader (as in
:mod:`telemetry.mcap_log`), ROS 2 messages through ``mcap_ros2``'s decoder (the one module
that imports it). ``NavSatFix`` fixes: ``status.status >= 0`` (``STATUS_NO_FIX`` is -1);
time: the message's ``header.stamp`` (else its log time). ``LocationFix``: every message a
fix; time: its ``timestamp`` (else its log time).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import numpy as np

from scenarios.errors import InputError
from telemetry.flightlogs.track import FlightLog, make_log

LOCATION_FIX = "foxglove.LocationFix"
NAV_SAT_FIX = ("sensor_msgs/msg/NavSatFix", "sensor_msgs/NavSatFix")


def read_mcap_fixes(path: str, topic: str | None = None) -> FlightLog:
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    from telemetry.mcap_log import protobuf_decoder

    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    decoders: dict[int, Callable[[bytes], Any] | None] = {}
    rows: dict[str, list[tuple[float, float, float, float, bool]]] = {}
    kinds: dict[str, str] = {}
    bad: dict[str, int] = {}
    problem = ""

    def decoder(ch: Any) -> Callable[[bytes], Any] | None:
        schema = schemas.get(ch.schema_id)
        name = getattr(schema, "name", "")
        if (topic is not None and ch.topic != topic) or name not in (LOCATION_FIX, *NAV_SAT_FIX):
            return None
        kinds[ch.topic] = name
        if ch.message_encoding == "json":
            return json.loads
        if ch.message_encoding == "protobuf" and schema is not None:
            return protobuf_decoder(schema)
        if ch.message_encoding == "cdr":
            from mcap_ros2.decoder import DecoderFactory

            return DecoderFactory().decoder_for("cdr", schema)
        return None

    try:
        with open(path, "rb") as f:
            for rec in StreamReader(f, validate_crcs=True).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                    decoders.pop(rec.id, None)
                elif isinstance(rec, Message):
                    ch = channels.get(rec.channel_id)
                    if ch is None:
                        continue
                    if rec.channel_id not in decoders:
                        try:
                            decoders[rec.channel_id] = decoder(ch)
                        except Exception:  # a broken schema: its messages are bad
                            decoders[rec.channel_id] = None
                            bad[ch.topic] = bad.get(ch.topic, 0)
                    decode = decoders[rec.channel_id]
                    if decode is None:
                        if ch.topic in bad:
                            bad[ch.topic] += 1
                        continue
                    try:
                        row = _row(decode(rec.data), kinds[ch.topic], rec.log_time)
                    except Exception:
                        row = None
                    if row is None:
                        bad[ch.topic] = bad.get(ch.topic, 0) + 1
                    else:
                        rows.setdefault(ch.topic, []).append(row)
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except Exception as exc:  # McapError, EOFError, zstd's ...: a cut file keeps what came
        problem = f"{type(exc).__name__}: {exc}".splitlines()[0]
    if not rows:
        topics = sorted({c.topic for c in channels.values()})
        what = f"no topic {topic!r} with" if topic is not None else "no topic of"
        cut = f"; the file ends early ({problem})" if problem else ""
        listed = f" (its topics: {', '.join(topics[:12])})" if topics else ""
        raise InputError(
            f"{path}: an MCAP file with {what} {LOCATION_FIX} or {NAV_SAT_FIX[0]} "
            f"messages{listed}{cut}"
        )
    if topic is None and len(rows) > 1:
        raise InputError(
            f"{path}: fixes on several topics ({', '.join(sorted(rows))}): name one with --topic"
        )
    ((name, data),) = rows.items()
    a = np.array([r[:4] for r in data], dtype=np.float64)
    fix = np.array([r[4] for r in data], dtype=np.bool_)
    log = make_log(
        path, "mcap", f"{name} ({kinds[name]})", a[:, 0], a[:, 1], a[:, 2], a[:, 3], fix
    )  # fmt: skip
    return log.with_problem(f"the file ends early ({problem})" if problem else "")


def _get(msg: Any, key: str) -> Any:
    return msg.get(key) if isinstance(msg, dict) else getattr(msg, key, None)


def _row(msg: Any, kind: str, log_time_ns: int) -> tuple[float, float, float, float, bool] | None:
    t = log_time_ns / 1e9
    if kind == LOCATION_FIX:
        stamp = _get(msg, "timestamp")
        fix = True
    else:
        stamp = _get(_get(msg, "header"), "stamp")
        status = _get(msg, "status")
        code = _get(status, "status")
        fix = code is not None and int(code) >= 0
    if stamp is not None:
        sec = _get(stamp, "sec")
        nsec = _get(stamp, "nsec")
        nsec = _get(stamp, "nanosec") if nsec is None else nsec
        if sec is not None and (int(sec) or int(nsec or 0)):
            t = int(sec) + int(nsec or 0) / 1e9
    lat, lon, alt = (_get(msg, k) for k in ("latitude", "longitude", "altitude"))
    if lat is None or lon is None:
        return None
    return (t, float(lat), float(lon), float(alt if alt is not None else 0.0), fix)
