"""ArduPilot DataFlash logs (binary ``.bin``, text ``.log``) and MAVLink telemetry logs
(``.tlog``), through pymavlink (the one module that imports it).

DataFlash: the ``GPS`` messages (instance 0 where they carry ``I``), fixes ``Status >= 3``.
Time: the boot clock ``TimeUS`` where the log has it (modern logs); else the fix's GPS time of
week (``TimeMS``, ArduCopter 3.1; ``Time``, 3.0), checked against the boot clock ``T`` where
the log has it (a step on which the two clocks differ by over a second is a time jump).
pymavlink cannot open some old text logs (ArduCopter 3.0's ``GPS`` has no ``Week``): those
are read by :func:`read_dataflash_text`, a plain parse of the ``FMT`` lines and the ``GPS``
rows.

A file cut short reads up to its last whole message; its ``problem`` says where it ends: a
binary log whose last message runs past the end of the file (:func:`dataflash_end_problem`:
the messages walked by the lengths of their ``FMT`` records, as pymavlink read them), a text
log whose last line has no end.

MAVLink: ``GPS_RAW_INT`` (fixes ``fix_type >= 3``; 1e-7 degrees, mm above MSL), else
``GLOBAL_POSITION_INT`` (every message a fix); time: the capture time the log writes before
every message.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
from typing import Any

import numpy as np

from scenarios.errors import InputError
from telemetry.flightlogs.track import FlightLog, LinkQuality, LogFormat, link_quality, make_log

#: A step on which the GPS and boot clocks differ by more than this (s) is a time jump.
CLOCK_JUMP_S = 1.0


@contextlib.contextmanager
def _quiet() -> Any:
    """pymavlink prints progress and warnings to stdout: kept off the command's output."""
    with contextlib.redirect_stdout(io.StringIO()):
        yield


def read_dataflash(path: str, binary: bool) -> FlightLog:
    from pymavlink import DFReader

    if not binary and _old_text_gps(path):
        return read_dataflash_text(path, "GPS rows without Week, which pymavlink cannot clock")
    lengths: dict[int, int] = {}
    try:
        with _quiet():
            log = DFReader.DFReader_binary(path) if binary else DFReader.DFReader_text(path)
            if binary:
                lengths = _lengths(log)
            rows = _messages(log, ("GPS", "RAD", "RSSI"))
    except Exception as exc:  # pymavlink raises what it meets (TypeError on ArduCopter 3.0)
        if binary:
            raise InputError(
                f"{path}: pymavlink cannot read it as a DataFlash log: "
                f"{type(exc).__name__}: {exc}".splitlines()[0]
            ) from None
        return read_dataflash_text(path, f"pymavlink: {type(exc).__name__}")
    gps = [(t, r) for t, r in rows if r.get("mavpackettype") == "GPS"]
    cut_line = None if binary else _cut_line(path)  # pymavlink reads no unended last line
    track = _dataflash_track(path, "dataflash" if binary else "dataflash-text", gps)
    ended = dataflash_end_problem(path, lengths) if binary else _text_end_problem(cut_line)
    track = track.with_problem(ended)
    if not track.source.startswith("GPS (TimeUS"):  # the link rows are on the boot clock
        return track
    return dataclasses.replace(track, link=_dataflash_link(rows, track.t0_s))


#: The two bytes every DataFlash message begins with (ArduPilot's ``HEAD_BYTE1/2``).
DATAFLASH_HEAD = b"\xa3\x95"


def _lengths(log: Any) -> dict[int, int]:
    """Message type -> length (with the header) of a binary log's ``FMT`` records, as
    pymavlink read them (its ``formats``)."""
    out: dict[int, int] = {}
    for t, f in getattr(log, "formats", {}).items():
        with contextlib.suppress(TypeError, ValueError, AttributeError):
            out[int(t)] = int(f.len)
    return out


def dataflash_end_problem(path: str, lengths: dict[int, int]) -> str:
    """How the binary DataFlash log at ``path`` ends early, or ``""``: its messages walked by
    ``lengths`` (message type -> length with its 3-byte header, from the log's ``FMT``
    records), skipping bytes that begin no known message (as pymavlink does), until one runs
    past the end of the file. Trailing bytes that begin no message (a block-based log's
    unused space) are not a cut."""
    import mmap

    if not lengths:
        return ""
    try:
        with open(path, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as data:
            n, pos = len(data), 0
            while True:
                pos = data.find(DATAFLASH_HEAD, pos)
                if pos < 0 or pos + 3 > n:
                    return ""
                length = lengths.get(data[pos + 2])
                if length is None or length < 3:
                    pos += 1
                    continue
                if pos + length > n:
                    return (
                        f"the file ends early: its last message is cut ({pos + length - n} of "
                        f"its {length} bytes missing at byte {n})"
                    )
                pos += length
    except (OSError, ValueError):  # unreadable now, or empty
        return ""


def _cut_line(path: str) -> str | None:
    """The last line of a text log when it has no line end (the file was cut inside it),
    else ``None``."""
    try:
        with open(path, "rb") as f:
            f.seek(0, 2)
            size = f.tell()
            f.seek(max(0, size - 4096))
            tail = f.read()
    except OSError:
        return None
    if not tail or tail.endswith(b"\n"):
        return None
    return tail.rsplit(b"\n", 1)[-1].decode("latin-1").strip()


def _text_end_problem(cut_line: str | None) -> str:
    """The ``problem`` of a text log whose last line was cut (:func:`_cut_line`): that line
    is not read."""
    return "" if cut_line is None else "the file ends early: its last line is cut, not read"


def _dataflash_link(rows: list[tuple[float, dict[str, Any]]], t0_s: float) -> LinkQuality | None:
    """ArduPilot's ``RAD.RSSI`` (telemetry radio, its own scale), else ``RSSI.RXRSSI`` (the RC
    receiver's)."""
    for kind, key, quantity in (("RAD", "RSSI", "radio RSSI"), ("RSSI", "RXRSSI", "RC RSSI")):
        d = [r for _, r in rows if r.get("mavpackettype") == kind]
        if d and "TimeUS" in d[0]:
            t = _column(d, "TimeUS") / 1e6
            q = link_quality(f"{kind}.{key}", quantity, "", t, _column(d, key), t0_s)
            if q is not None:
                return q
    return None


def _old_text_gps(path: str) -> bool:
    """A text log whose ``GPS`` format has neither ``TimeUS`` nor ``Week``/``GWk``
    (ArduCopter 3.0: ``Status,Time,...``)."""
    try:
        with open(path, encoding="latin-1") as f:
            for line in f:
                parts = [p.strip() for p in line.split(",")]
                if parts[0] == "FMT" and len(parts) >= 6 and parts[3] == "GPS":
                    return not {"TimeUS", "Week", "GWk"} & set(parts[5:])
    except OSError:
        return False
    return False


def _messages(log: Any, types: tuple[str, ...]) -> list[tuple[float, dict[str, Any]]]:
    out: list[tuple[float, dict[str, Any]]] = []
    try:
        while True:
            msg = log.recv_match(type=list(types))
            if msg is None:
                return out
            out.append((float(getattr(msg, "_timestamp", np.nan)), msg.to_dict()))
    finally:
        close = getattr(log, "close", None)
        if close is not None:
            close()


def _column(rows: list[dict[str, Any]], key: str) -> np.ndarray:
    return np.array([_num(r.get(key)) for r in rows], dtype=np.float64)


def _num(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def _dataflash_track(
    path: str, fmt: LogFormat, timed: list[tuple[float, dict[str, Any]]], how: str = ""
) -> FlightLog:
    rows = [r for _, r in timed if int(_num(r.get("I", 0)) or 0) == 0]
    if not rows:
        raise InputError(f"{path}: a DataFlash log with no GPS messages")
    first = rows[0]
    status = _column(rows, "Status")
    lat, lon, alt = _column(rows, "Lat"), _column(rows, "Lng"), _column(rows, "Alt")
    jumps: tuple[str, ...] = ()
    if "TimeUS" in first:
        t = _column(rows, "TimeUS") / 1e6
        clock = "TimeUS"
    else:
        clock = "TimeMS" if "TimeMS" in first else "Time"
        t = _column(rows, clock) / 1e3
        if "T" in first:
            jumps = _clock_jumps(t, _column(rows, "T") / 1e3, status >= 3)
    source = f"GPS ({clock}{'; ' + how if how else ''})"
    return make_log(path, fmt, source, t, lat, lon, alt, status >= 3, time_jumps=jumps)


def _clock_jumps(gps_s: np.ndarray, boot_s: np.ndarray, fix: np.ndarray) -> tuple[str, ...]:
    """Steps between consecutive fixes on which the GPS clock and the boot clock differ by
    more than :data:`CLOCK_JUMP_S`."""
    g, b = gps_s[fix], boot_s[fix]
    if len(g) < 2:
        return ()
    d = np.diff(g) - np.diff(b)
    out = []
    for i in np.flatnonzero(np.abs(d) > CLOCK_JUMP_S).tolist():
        out.append(
            f"GPS time steps {g[i + 1] - g[i]:.3f} s after fix {i + 1} (t = {g[i] - g[0]:.3f} s)"
            f" while the boot clock steps {b[i + 1] - b[i]:.3f} s"
        )
    return tuple(out)


def read_dataflash_text(path: str, why: str = "") -> FlightLog:
    """A text DataFlash log by a plain parse: the ``FMT`` line of ``GPS`` names its columns,
    every line that starts with ``GPS,`` is a row (a line run into another, such as
    ``FMTGPS, ...``, is not)."""
    try:
        with open(path, encoding="latin-1") as f:
            text = f.read()
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    columns: list[str] | None = None
    rows: list[tuple[float, dict[str, Any]]] = []
    cut_line = _cut_line(path)
    lines = text.splitlines()
    for line in lines[:-1] if cut_line is not None else lines:
        parts = [p.strip() for p in line.split(",")]
        if parts[0] == "FMT" and len(parts) >= 6 and parts[3] == "GPS":
            columns = parts[5:]
        elif parts[0] == "GPS" and columns is not None and len(parts) == len(columns) + 1:
            rows.append((np.nan, dict(zip(columns, parts[1:], strict=True))))
    if columns is None:
        raise InputError(f"{path}: a text DataFlash log with no GPS format (FMT) line")
    if not rows:
        raise InputError(f"{path}: a text DataFlash log with no GPS rows")
    how = "plain-text parse" + (f" ({why})" if why else "")
    track = _dataflash_track(path, "dataflash-text", rows, how)
    return track.with_problem(_text_end_problem(cut_line))


def read_tlog(path: str) -> FlightLog:
    from pymavlink import mavutil

    try:
        with _quiet():
            log = mavutil.mavlogfile(path)
            rows = _messages(log, ("GPS_RAW_INT", "GLOBAL_POSITION_INT", "RADIO_STATUS"))
    except Exception as exc:
        raise InputError(
            f"{path}: pymavlink cannot read it as a MAVLink log: {type(exc).__name__}: {exc}"
        ) from None
    radio = [(t, r) for t, r in rows if r.get("mavpackettype") == "RADIO_STATUS"]
    raw = [(t, r) for t, r in rows if r.get("mavpackettype") == "GPS_RAW_INT"]
    kind = "GPS_RAW_INT" if raw else "GLOBAL_POSITION_INT"
    use = raw or [(t, r) for t, r in rows if r.get("mavpackettype") == kind]
    if not use:
        raise InputError(f"{path}: a MAVLink log with no GPS_RAW_INT or GLOBAL_POSITION_INT")
    d = [r for _, r in use]
    t = np.array([t for t, _ in use], dtype=np.float64)
    lat, lon, alt = _column(d, "lat") / 1e7, _column(d, "lon") / 1e7, _column(d, "alt") / 1e3
    fix = _column(d, "fix_type") >= 3 if raw else np.ones(len(d), dtype=np.bool_)
    import datetime as dt

    start = None
    if fix.any() and np.isfinite(t[np.argmax(fix)]) and t[np.argmax(fix)] > 3.2e8:
        start = dt.datetime.fromtimestamp(t[np.argmax(fix)], dt.UTC).strftime(
            "%Y-%m-%dT%H:%M:%S.%fZ"
        )
    track = make_log(path, "tlog", kind, t, lat, lon, alt, fix, start_utc=start)
    if not radio:
        return track
    rt = np.array([t for t, _ in radio], dtype=np.float64)
    rssi = _column([r for _, r in radio], "rssi")  # a SiK radio's scale; 255: unknown
    q = link_quality("RADIO_STATUS.rssi", "radio RSSI", "", rt, rssi, track.t0_s, (255.0,))
    return dataclasses.replace(track, link=q)
