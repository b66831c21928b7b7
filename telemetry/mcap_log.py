"""The MCAP seam: the only module that imports ``mcap`` or ``foxglove`` (the SDK).

:func:`write_log` writes one run's log with the Foxglove SDK's MCAP writer (Rust; the ``mcap``
package's pure-Python writer cost about 5 us a message, several times the SDK's, and was the
larger part of the telemetry overhead): JSON channels with JSON schemas (Foxglove's schema
names for ``/uav/fix``, ``/uav/pose`` and ``/scene``), message times in simulation
nanoseconds, zstd chunks closed at every simulated second (a crash loses at most that much),
the scenario file's text as the attachment ``scenario.toml`` and the run's facts as the
metadata record ``tether.run`` (both written first, so a truncated log still carries them);
:class:`LogWriter` writes a log as a run's messages come in, and records known only at the
end (``tether.flight``: how the flight ended) as it closes.
A channel is declared in the file with its first message (the SDK's writer does that), so a
run without outages has no ``/link/outage`` channel.

:func:`read_log` reads a log in one forward pass (``mcap``'s stream reader), so it also reads
a truncated one: it keeps every message before the cut and says how many it recovered.
"""

from __future__ import annotations

import functools
import json
import struct
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import foxglove
import numpy as np
from foxglove.mcap import MCAPCompression, MCAPWriteOptions
from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from numpy.typing import NDArray

from scenarios.errors import InputError
from telemetry.messages import to_json
from telemetry.schemas import CHANNELS

PROFILE = ""  # no ROS profile: plain JSON channels
SCENARIO_ATTACHMENT = "scenario.toml"
RUN_METADATA = "tether.run"  # the run's facts, written first
FLIGHT_METADATA = "tether.flight"  # how the flight ended, written last


@functools.cache
def _schema_bytes(topic: str) -> bytes:
    return to_json(CHANNELS[topic])


def write_log(
    path: str | Path,
    messages: Iterable[tuple[int, str, Mapping[str, Any] | bytes]],
    *,
    scenario_text: str,
    metadata: Mapping[str, str],
    station_names: tuple[str, ...],
    flush_every_ns: int = 1_000_000_000,
) -> int:
    """Write one run's log to ``path`` (created or replaced) in one go; see :class:`LogWriter`
    for the parameters. Returns the number of messages written."""
    log = LogWriter(
        path,
        scenario_text=scenario_text,
        metadata=metadata,
        station_names=station_names,
        flush_every_ns=flush_every_ns,
    )
    try:
        log.write(messages)
    finally:
        count = log.close()
    return count


class LogWriter:
    """One run's log, written as its messages come in.

    Parameters
    ----------
    path : str or Path
        The ``.mcap`` file (created or replaced); missing folders are created.
    scenario_text : str
        The scenario file's TOML, stored first as the attachment ``scenario.toml``.
    metadata : mapping of str to str
        The ``tether.run`` metadata record, written first.
    station_names : tuple of str
        Stored as channel metadata ``stations`` (JSON list) on the ``/link/*`` channels.
    flush_every_ns : int
        Chunks are closed whenever the log time enters a new window of this length (ns).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        scenario_text: str,
        metadata: Mapping[str, str],
        station_names: tuple[str, ...],
        flush_every_ns: int = 1_000_000_000,
    ) -> None:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        # private: nothing else sees these channels; dropping it closes them, so it is kept
        self._ctx = ctx = foxglove.Context()
        options = MCAPWriteOptions(
            compression=MCAPCompression.Zstd,
            profile=PROFILE,
            compression_threads=0,  # compress on the calling thread: no threads per run
        )
        try:
            self._writer = foxglove.open_mcap(
                p, allow_overwrite=True, context=ctx, writer_options=options
            )
        except (OSError, RuntimeError) as exc:
            raise InputError(f"{p}: cannot write the MCAP log: {exc}") from None
        self._channels: dict[str, foxglove.Channel] = {}
        self._flush_every_ns = flush_every_ns
        self.count = 0
        self._last = -1
        self._window_end = -1  # the log time at which the open chunk is closed
        self._closed = False
        try:
            self._writer.attach(
                log_time=0,
                create_time=0,
                name=SCENARIO_ATTACHMENT,
                media_type="application/toml",
                data=scenario_text.encode(),
            )
            self._writer.write_metadata(RUN_METADATA, dict(metadata))
            stations = {"stations": json.dumps(list(station_names))}
            self._channels = {  # public Channel objects (see _forget); messages go to .base
                topic: foxglove.Channel(
                    topic,
                    schema=foxglove.Schema(
                        name=schema["title"], encoding="jsonschema", data=_schema_bytes(topic)
                    ),
                    message_encoding="json",
                    context=ctx,
                    metadata=stations if topic.startswith("/link/") else {},
                )
                for topic, schema in CHANNELS.items()
            }
        except BaseException:
            self.close()
            raise
        self._log = {topic: ch.base.log for topic, ch in self._channels.items()}

    def write(self, messages: Iterable[tuple[int, str, Mapping[str, Any] | bytes]]) -> None:
        """Write ``(log_time_ns, topic, message)`` in time order, after those written before;
        topics from :data:`telemetry.schemas.CHANNELS`; a message is a JSON-ready mapping or
        its JSON text (UTF-8).

        Raises
        ------
        ValueError
            A message out of time order or on an unknown topic (a programming error).
        """
        log, writer, every = self._log, self._writer, self._flush_every_ns
        count, last, window_end = self.count, self._last, self._window_end
        try:
            for t_ns, topic, msg in messages:
                if t_ns < last:
                    raise ValueError(f"message on {topic} at {t_ns} ns is before {last} ns")
                if t_ns >= window_end:
                    if window_end >= 0:
                        writer.flush()  # close the chunk: a crash loses at most one window
                    window_end = (t_ns // every + 1) * every
                try:
                    send = log[topic]
                except KeyError:
                    raise ValueError(f"unknown topic {topic!r}") from None
                send(msg if msg.__class__ is bytes else to_json(msg), t_ns, None)
                count += 1
                last = t_ns
        finally:
            self.count, self._last, self._window_end = count, last, window_end

    def close(self, metadata: Mapping[str, Mapping[str, str]] | None = None) -> int:
        """Write the metadata records ``metadata`` (name -> record; ones known only at the
        end), finish the file and return the number of messages written."""
        if not self._closed:
            self._closed = True
            try:
                for name, record in (metadata or {}).items():
                    self._writer.write_metadata(name, dict(record))
            finally:
                self._writer.close()
                _forget(self._channels.values())
        return self.count


def _forget(channels: Iterable[foxglove.Channel]) -> None:
    """Drop the SDK's module-level references to a finished log's channels (it keeps every
    channel ever made, about 19 kB a log: a leak over a sweep of thousands of runs)."""
    registry = getattr(foxglove.channel, "_channels_by_id", None)
    for ch in channels:
        ch.close()
        if isinstance(registry, dict):
            registry.pop(ch.id(), None)


@dataclass(frozen=True)
class LogContent:
    """What a log holds, read back in one pass.

    ``messages[topic]``: ``(log_time_ns, decoded JSON)`` pairs in file order. ``truncated``:
    the file ended before its footer; ``problem`` says how reading stopped (empty when it
    ended cleanly).
    """

    path: str
    scenario_text: str | None
    metadata: dict[str, dict[str, str]]
    schemas: dict[str, str]
    channel_metadata: dict[str, dict[str, str]]
    messages: dict[str, list[tuple[int, Any]]]
    truncated: bool
    problem: str = ""
    attachments: tuple[str, ...] = field(default=())

    @property
    def message_count(self) -> int:
        return sum(len(v) for v in self.messages.values())

    def times(self, topic: str) -> NDArray[np.int64]:
        return np.array([t for t, _ in self.messages.get(topic, [])], dtype=np.int64)


def read_log(path: str | Path) -> LogContent:
    """Read ``path`` forward to its end or to where it was cut.

    One pass with ``mcap``'s stream reader (CRCs checked): everything before a cut is kept,
    and :attr:`LogContent.truncated` / :attr:`LogContent.problem` say that and how it ended.

    Raises
    ------
    InputError
        One line naming the file: it is missing, unreadable, not an MCAP file, or cut before
        its first record.
    """
    p = Path(path)
    try:
        f = p.open("rb")
    except FileNotFoundError:
        raise InputError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{p}: is a directory, not an MCAP log") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read: {exc.strerror or exc}") from None
    schemas: dict[int, str] = {}
    channels: dict[int, Channel] = {}
    messages: dict[str, list[tuple[int, Any]]] = {}
    metadata: dict[str, dict[str, str]] = {}
    chan_meta: dict[str, dict[str, str]] = {}
    attachments: list[str] = []
    scenario_text: str | None = None
    footer = False
    problem = ""
    records = 0
    with f:
        head = f.read(8)
        if len(head) < 8 or not head.startswith(b"\x89MCAP"):
            raise InputError(f"{p}: not an MCAP file" + (" (empty)" if not head else ""))
        f.seek(0)
        reader = StreamReader(f, validate_crcs=True)
        try:
            for rec in reader.records:
                records += 1
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec.name
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                    chan_meta[rec.topic] = dict(rec.metadata)
                elif isinstance(rec, Message):
                    ch = channels.get(rec.channel_id)
                    if ch is None or ch.message_encoding != "json":
                        continue
                    messages.setdefault(ch.topic, []).append((rec.log_time, json.loads(rec.data)))
                elif isinstance(rec, Attachment):
                    attachments.append(rec.name)
                    if rec.name == SCENARIO_ATTACHMENT:
                        scenario_text = rec.data.decode("utf-8", errors="replace")
                elif isinstance(rec, Metadata):
                    metadata[rec.name] = dict(rec.metadata)
                elif isinstance(rec, Footer):
                    footer = True
        except (McapError, EOFError, ValueError, OSError, struct.error) as exc:
            # a cut mid-record or mid-chunk: keep what came before
            problem = f"{type(exc).__name__}: {exc}".strip().rstrip(":")
        except Exception as exc:  # zstd raises its own error type on a cut chunk
            if "zstd" not in type(exc).__module__.lower() and "Zstd" not in type(exc).__name__:
                raise
            problem = f"{type(exc).__name__}: {exc}"
    if records == 0:
        raise InputError(f"{p}: an MCAP file cut before its first record ({problem or 'empty'})")
    topic_schema = {ch.topic: schemas.get(ch.schema_id, "") for ch in channels.values()}
    return LogContent(
        path=str(p),
        scenario_text=scenario_text,
        metadata=metadata,
        schemas=topic_schema,
        channel_metadata=chan_meta,
        messages=messages,
        truncated=not footer,
        problem=problem if not footer else "",
        attachments=tuple(attachments),
    )
