"""PX4 ULog (``.ulg``) tracks, through pyulog (the one module that imports it).

The GNSS topic ``vehicle_gps_position`` (else ``sensor_gps``; instance 0), its fixes those
with ``fix_type >= 3``; field names old (``lat``/``lon`` in 1e-7 degrees, ``alt`` in mm
above MSL) or new (``latitude_deg``, ``longitude_deg``, ``altitude_msl_m``). A log with
neither topic falls back to the estimator's ``vehicle_global_position`` (degrees and metres,
every sample a fix). Times are the topic's ``timestamp`` (microseconds).

A file cut short (a log copied while written, a download stopped) still reads up to its last
whole message; its ``problem`` says where it ends (:func:`ulog_end_problem`: the messages'
own sizes, walked from the header, run past the end of the file) or that pyulog met corrupt
data (its ``file_corruption``).

Link quality: the modem's ``cellular_status`` in the unit its layout defines
(:func:`cellular_fields`: SINR in dB, RSRP in dBm, or a percentage), else the telemetry
radio's ``radio_status`` RSSI on the radio's own scale.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as dt
import io
import struct
from typing import Any

import numpy as np

from scenarios.errors import InputError
from telemetry.flightlogs.track import FlightLog, LinkQuality, link_quality, make_log

GNSS_TOPICS = ("vehicle_gps_position", "sensor_gps")
ESTIMATE_TOPIC = "vehicle_global_position"
CELLULAR = "cellular_status"
#: A link-quality field: ``(topic, field, quantity, unit, scale, invalid raw values)``; the value
#: is the raw one times ``scale``.
LinkField = tuple[str, str, str, str, float, tuple[float, ...]]
#: ``radio_status.rssi``: a telemetry radio's own scale (PX4's RadioStatus.msg gives no unit;
#: SiK: 0-255), read after the modem's fields.
RADIO_FIELDS: tuple[LinkField, ...] = (
    ("radio_status", "rssi", "radio RSSI", "", 1.0, ()),
    ("radio_status", "remote_rssi", "remote radio RSSI", "", 1.0, ()),
)


def cellular_fields(fields: dict[str, str]) -> tuple[LinkField, ...]:
    """The link-quality fields of a ``cellular_status`` whose format (the log's own ``F``
    record) has these fields (name -> C type), best first, each with the unit its PX4
    definition (``msg/CellularStatus.msg``) gives:

    - ``sinr`` (float, dB, 0: invalid) and ``rx_level`` (float, dBm, 0: invalid; the RSRP on
      LTE), in the layout that has them;
    - ``quality`` where ``status`` is a ``uint16`` bitmap: "RSSI/RSRP, absolute value
      [dBm]", read as minus that (0 and 255 taken as no reading);
    - ``quality`` otherwise: the signal quality in percent (255: unknown).
    """
    out: list[LinkField] = []
    if "sinr" in fields:
        out.append((CELLULAR, "sinr", "SINR", "dB", 1.0, (0.0,)))
    if "rx_level" in fields:
        out.append((CELLULAR, "rx_level", "RSRP", "dBm", 1.0, (0.0,)))
    if "quality" in fields:
        if fields.get("status") == "uint16_t":
            out.append((CELLULAR, "quality", "RSSI/RSRP", "dBm", -1.0, (0.0, 255.0)))
        else:
            out.append((CELLULAR, "quality", "cellular signal quality", "%", 1.0, (255.0,)))
    return tuple(out)


def read_ulog(path: str) -> FlightLog:
    from pyulog import ULog

    try:
        with contextlib.redirect_stdout(io.StringIO()):  # pyulog prints its warnings
            ulog = ULog(
                path,
                message_name_filter_list=[
                    *GNSS_TOPICS, ESTIMATE_TOPIC, CELLULAR, *{f[0] for f in RADIO_FIELDS},
                ],
            )  # fmt: skip
    except Exception as exc:  # pyulog raises what it meets: struct.error, IndexError, ...
        raise InputError(
            f"{path}: pyulog cannot read it as a ULog: {type(exc).__name__}: {exc}"
        ) from None
    found = {(d.name, d.multi_id): d.data for d in ulog.data_list}
    for topic in (*GNSS_TOPICS, ESTIMATE_TOPIC):
        data = found.get((topic, 0))
        if data is not None and len(data.get("timestamp", ())):
            log = _track(path, topic, data)
            cell = ulog.message_formats.get(CELLULAR)
            cell_fields = {} if cell is None else {name: ty for ty, _, name in cell.fields}
            link_fields = (*cellular_fields(cell_fields), *RADIO_FIELDS)
            ended = (
                "pyulog met corrupt data and skipped it"
                if ulog.file_corruption
                else ulog_end_problem(path)
            )
            return dataclasses.replace(
                log.with_problem(ended), link=_link(found, log.t0_s, link_fields)
            )
    names = sorted({d.name for d in ulog.data_list})
    raise InputError(
        f"{path}: a ULog with no GNSS position topic ({', '.join((*GNSS_TOPICS, ESTIMATE_TOPIC))}"
        f"){': it has ' + ', '.join(names) if names else ''}"
    )


#: The ULog file header's size: the magic (7 bytes), the version and a uint64 timestamp
#: (PX4's "ULog File Format", Header).
ULOG_HEADER_BYTES = 16


def ulog_end_problem(path: str) -> str:
    """How the ULog at ``path`` ends early, or ``""``: each message is a ``uint16 msg_size``,
    a ``uint8 msg_type`` and ``msg_size`` bytes (PX4's "ULog File Format", Definitions and
    Data sections), so the sizes walked from the header land exactly on the file's end unless
    the last message was cut. A file cut between two messages cannot be told from a whole
    one."""
    import mmap

    try:
        with open(path, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as data:
            n = len(data)
            pos = ULOG_HEADER_BYTES
            size = struct.Struct("<H").unpack_from
            while pos + 3 <= n:
                pos += 3 + size(data, pos)[0]
    except (OSError, ValueError):  # unreadable now, or empty (mmap refuses 0 bytes)
        return ""
    if pos == n:
        return ""
    if pos < n:
        return f"the file ends early: cut inside a message header at byte {n}"
    return f"the file ends early: its last message is cut ({pos - n} bytes missing at byte {n})"


def _track(path: str, topic: str, d: dict[str, Any]) -> FlightLog:
    t = np.asarray(d["timestamp"], dtype=np.float64) / 1e6
    if "latitude_deg" in d:
        lat = np.asarray(d["latitude_deg"], dtype=np.float64)
        lon = np.asarray(d["longitude_deg"], dtype=np.float64)
        alt = np.asarray(d["altitude_msl_m"], dtype=np.float64)
    elif topic == ESTIMATE_TOPIC:
        lat = np.asarray(d["lat"], dtype=np.float64)
        lon = np.asarray(d["lon"], dtype=np.float64)
        alt = np.asarray(d["alt"], dtype=np.float64)
    elif "lat" in d:
        lat = np.asarray(d["lat"], dtype=np.float64) / 1e7
        lon = np.asarray(d["lon"], dtype=np.float64) / 1e7
        alt = np.asarray(d["alt"], dtype=np.float64) / 1e3
    else:
        raise InputError(f"{path}: {topic} has no latitude field (lat or latitude_deg)")
    fix = np.asarray(d["fix_type"]) >= 3 if "fix_type" in d else np.ones(len(t), dtype=np.bool_)
    start = None
    utc = d.get("time_utc_usec")
    if utc is not None and fix.any():
        first = int(np.asarray(utc)[np.argmax(fix)])
        if first > 0:
            start = _rfc3339(first / 1e6)
    return make_log(path, "ulog", topic, t, lat, lon, alt, fix, start_utc=start)


def _link(
    found: dict[tuple[str, int], dict[str, Any]], t0_s: float, fields: tuple[LinkField, ...]
) -> LinkQuality | None:
    """The first of ``fields`` the log holds usable samples of (instance 0)."""
    for topic, key, quantity, unit, scale, invalid in fields:
        data = found.get((topic, 0))
        if data is None or key not in data:
            continue
        t = np.asarray(data["timestamp"], dtype=np.float64) / 1e6
        raw = np.asarray(data[key], dtype=np.float64)
        raw = np.where(np.isin(raw, invalid), np.nan, raw)  # left out by link_quality
        q = link_quality(f"{topic}.{key}", quantity, unit, t, raw * scale, t0_s)
        if q is not None:
            return q
    return None


def _rfc3339(unix_s: float) -> str | None:
    try:
        when = dt.datetime.fromtimestamp(unix_s, dt.UTC)
    except (OverflowError, OSError, ValueError):
        return None
    if when.year < 1980:
        return None
    return when.strftime("%Y-%m-%dT%H:%M:%S.%fZ")
