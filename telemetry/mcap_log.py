"""The MCAP seam: with :mod:`telemetry.messages`, :mod:`telemetry.scene` and
:mod:`telemetry.layout`, the only modules that import ``foxglove`` (the SDK, which writes),
and the only one that imports ``mcap`` and ``google.protobuf`` (which read).

:class:`LogWriter` writes one run's log with the Foxglove SDK's MCAP writer (Rust) as its
messages come in: the Foxglove channels through the SDK's typed channels
(``foxglove.channels``, protobuf with the SDK's schemas), the project channels as JSON with
the schemas of :mod:`telemetry.schemas`; zstd chunks closed at every simulated second (a crash
loses at most that much); the scenario file's text as the attachment ``scenario.toml`` and
the run's facts as the metadata record ``tether.run`` (both written first, so a truncated log
still carries them), and records known only at the end (``tether.flight``: how the flight
ended) as it closes. A channel is declared in the file with its first message (the SDK's
writer does that), so a run without outages has no ``/link/outage`` channel. A write that
fails (a full disk, an I/O error) is one :class:`LogWriteError` line naming the file.

:func:`read_log` reads a log in one forward pass (``mcap``'s stream reader), so it also reads
a truncated one: it keeps every message before the cut and says how many it recovered. JSON
messages come back as parsed JSON, protobuf ones decoded with the descriptors the file
carries; a message that does not decode is counted, not kept.
"""

from __future__ import annotations

import json
import logging
import os
import struct
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import foxglove
import foxglove.channels as fc
import numpy as np
from foxglove.mcap import MCAPCompression, MCAPWriteOptions
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from numpy.typing import NDArray

from scenarios.errors import InputError
from telemetry.encoding import to_json
from telemetry.schemas import JSON_CHANNELS

PROFILE = ""  # no ROS profile
SCENARIO_ATTACHMENT = "scenario.toml"
RUN_METADATA = "tether.run"  # the run's facts, written first
FLIGHT_METADATA = "tether.flight"  # how the flight ended, written last
FLIGHT_LOG_METADATA = "tether.flight_log"  # a review's flight log: file, format, problem

#: Foxglove topic -> the SDK's typed channel.
FOXGLOVE_CHANNELS: dict[str, Callable[..., Any]] = {
    "/uav/fix": fc.LocationFixChannel,
    "/gnss/fix": fc.LocationFixChannel,
    "/nav/estimate": fc.LocationFixChannel,
    "/uav/pose": fc.PoseInFrameChannel,
    "/tf": fc.FrameTransformsChannel,
    "/scene/static": fc.SceneUpdateChannel,
    "/scene/flown": fc.SceneUpdateChannel,
    "/scene/uav": fc.SceneUpdateChannel,
    "/events": fc.LogChannel,
    "/map": fc.GeoJsonChannel,
    "/radio/map": fc.GridChannel,
}
#: Every topic a run's log may hold.
TOPICS = (*FOXGLOVE_CHANNELS, *JSON_CHANNELS)


class LogWriteError(InputError):
    """The log, once opened, could not be written on (a full disk, an I/O error); what was
    written before stays in the file. (A log that cannot be opened is an InputError.)"""


def _quiet_sdk() -> None:
    """Route the SDK's own log lines (one per message after a failed write) to Python's
    logging above every level, so a full disk is the one line :class:`LogWriteError` says;
    without configuring the root logger (the SDK would otherwise call ``basicConfig``)."""
    root = logging.getLogger()
    stub = logging.NullHandler()
    root.addHandler(stub)
    try:
        foxglove.set_log_level("CRITICAL")  # only the first call in a process counts
    finally:
        root.removeHandler(stub)


_quiet_sdk()


class _JsonChannels:
    """The project channels of one SDK context. The SDK keeps a reference to every JSON
    channel ever made (a leak of ~19 kB a log over a sweep of thousands of runs), so these are
    kept in a pool and reused by the next log instead of made anew."""

    _idle: list[_JsonChannels] = []

    def __init__(self) -> None:
        self.ctx = foxglove.Context()
        self.channels = {
            topic: foxglove.Channel(
                topic,
                schema=foxglove.Schema(
                    name=schema["title"], encoding="jsonschema", data=to_json(schema)
                ),
                message_encoding="json",
                context=self.ctx,
            )
            for topic, schema in JSON_CHANNELS.items()
        }

    @classmethod
    def take(cls) -> _JsonChannels:
        return cls._idle.pop() if cls._idle else cls()

    def give_back(self) -> None:
        self._idle.append(self)


def write_log(
    path: str | Path,
    messages: Iterable[tuple[int, str, Any]],
    *,
    scenario_text: str,
    metadata: dict[str, str],
    flush_every_ns: int = 1_000_000_000,
) -> int:
    """Write one run's log to ``path`` (created or replaced) in one go; see :class:`LogWriter`
    for the parameters. Returns the number of messages written."""
    log = LogWriter(
        path, scenario_text=scenario_text, metadata=metadata, flush_every_ns=flush_every_ns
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
    flush_every_ns : int
        Chunks are closed whenever the log time enters a new window of this length (ns).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        scenario_text: str,
        metadata: dict[str, str],
        flush_every_ns: int = 1_000_000_000,
    ) -> None:
        self.path = p = Path(path)
        try:
            p.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"{p}: cannot write the MCAP log: {exc.strerror or exc}") from None
        self._json = _JsonChannels.take()
        ctx = self._json.ctx
        options = MCAPWriteOptions(
            compression=MCAPCompression.Zstd,
            profile=PROFILE,
            compression_threads=0,  # compress on the calling thread: no threads per run
        )
        self._closed = False
        try:
            self._writer = foxglove.open_mcap(
                p, allow_overwrite=True, context=ctx, writer_options=options
            )
        except (OSError, RuntimeError) as exc:
            self._json.give_back()
            self._closed = True
            raise InputError(f"{p}: cannot write the MCAP log: {exc}") from None
        self._flush_every_ns = flush_every_ns
        self.count = 0
        #: The topics written so far (at least one message each).
        self.topics: set[str] = set()
        self._last = -1
        self._window_end = -1  # the log time at which the open chunk is closed
        self._typed = [make(topic, context=ctx) for topic, make in FOXGLOVE_CHANNELS.items()]
        self._log: dict[str, Callable[..., None]] = {
            topic: ch.log for topic, ch in zip(FOXGLOVE_CHANNELS, self._typed, strict=True)
        }
        self._log |= {topic: ch.log for topic, ch in self._json.channels.items()}
        try:
            self._writer.attach(
                log_time=0,
                create_time=0,
                name=SCENARIO_ATTACHMENT,
                media_type="application/toml",
                data=scenario_text.encode(),
            )
            self._writer.write_metadata(RUN_METADATA, dict(metadata))
        except BaseException:
            self.close()
            raise

    def write(self, messages: Iterable[tuple[int, str, Any]]) -> None:
        """Write ``(log_time_ns, topic, message)`` in time order, after those written before;
        topics from :data:`TOPICS`; a Foxglove topic's message is the SDK's typed message, a
        project topic's its JSON text (UTF-8 bytes).

        Raises
        ------
        ValueError
            A message out of time order or on an unknown topic (a programming error).
        LogWriteError
            The file could not be written (one line).
        """
        log, every, topics = self._log, self._flush_every_ns, self.topics
        count, last, window_end = self.count, self._last, self._window_end
        try:
            for t_ns, topic, msg in messages:
                if t_ns < last:
                    raise ValueError(f"message on {topic} at {t_ns} ns is before {last} ns")
                if t_ns >= window_end:
                    if window_end >= 0:
                        self._flush()  # close the chunk: a crash loses at most one window
                    window_end = (t_ns // every + 1) * every
                try:
                    send = log[topic]
                except KeyError:
                    raise ValueError(f"unknown topic {topic!r}") from None
                send(msg, log_time=t_ns)
                topics.add(topic)
                count += 1
                last = t_ns
        finally:
            self.count, self._last, self._window_end = count, last, window_end

    def _flush(self) -> None:
        try:
            self._writer.flush()
        except RuntimeError as exc:
            raise self._failed(exc) from None

    def _failed(self, exc: BaseException) -> LogWriteError:
        return LogWriteError(
            f"{self.path}: writing the MCAP log failed (a full disk or an I/O error), "
            f"what was written before is kept ({exc})"
        )

    def close(self, metadata: dict[str, dict[str, str]] | None = None) -> int:
        """Write the metadata records ``metadata`` (name -> record; ones known only at the
        end), finish the file and return the number of messages written.

        Raises :class:`LogWriteError` when the file could not be finished."""
        if self._closed:
            return self.count
        self._closed = True
        try:
            for name, record in (metadata or {}).items():
                self._writer.write_metadata(name, dict(record))
            self._writer.close()
        except RuntimeError as exc:
            raise self._failed(exc) from None
        finally:
            for ch in self._typed:
                ch.close()
            self._json.give_back()
        return self.count


@dataclass(frozen=True)
class Undecodable:
    """A message that did not decode (kept in its place, with why)."""

    problem: str


@dataclass(frozen=True)
class LogContent:
    """What a log holds, read back in one pass.

    ``messages[topic]``: ``(log_time_ns, message)`` pairs in file order: parsed JSON for a
    JSON channel, a decoded protobuf message for a protobuf one, an :class:`Undecodable` for
    one that did not decode (bad JSON, bad protobuf, an unknown encoding), counted in
    ``undecodable[topic]``. ``truncated``:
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
    undecodable: dict[str, int] = field(default_factory=dict)
    seen: int = -1  # message records read, on every topic (-1: those kept)
    #: reading stopped before the file's end (a CRC failure, a flipped byte, a record
    #: claiming more than exists): damaged, not cut; ``truncated`` is set too
    damaged: bool = False

    @property
    def message_count(self) -> int:
        """Messages recovered from the file (on every topic, decoded or not)."""
        return self.seen if self.seen >= 0 else sum(len(v) for v in self.messages.values())

    def times(self, topic: str) -> NDArray[np.int64]:
        return np.array([t for t, _ in self.messages.get(topic, [])], dtype=np.int64)


def protobuf_decoder(schema: Schema) -> Callable[[bytes], Any]:
    """A decoder for messages of ``schema`` (encoding ``protobuf``: its data is a
    ``FileDescriptorSet``, its name the message type)."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
    return cls.FromString


def _stopped_inside(f: Any) -> bool:
    """Reading of the open file ``f`` stopped before its end: what stopped it is damage in
    the file, not the end of a cut one."""
    try:
        here = f.tell()
        return bool(here < os.fstat(f.fileno()).st_size)
    except (OSError, ValueError):
        return False


def read_log(path: str | Path, topics: Iterable[str] | None = None) -> LogContent:
    """Read ``path`` forward to its end or to where it was cut; ``topics``: decode only the
    messages of these (all when ``None``).

    One pass with ``mcap``'s stream reader (CRCs checked): everything before a cut is kept,
    and :attr:`LogContent.truncated` / :attr:`LogContent.problem` say that and how it ended.

    Raises
    ------
    InputError
        One line naming the file: it is missing, unreadable, not a regular file, not an MCAP
        file, or cut before its first record.
    """
    p = Path(path)
    try:
        if p.exists() and not p.is_file() and not p.is_dir():
            raise InputError(f"{p}: not a regular file")
        f = p.open("rb")
    except FileNotFoundError:
        raise InputError(f"{p}: no such file") from None
    except IsADirectoryError:
        logs = sorted(p.glob("*.mcap"))[:2]  # a run's folder: name the log it holds
        hint = f" (it holds {logs[0]})" if len(logs) == 1 else ""
        raise InputError(f"{p}: is a directory, not an MCAP log{hint}") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read: {exc.strerror or exc}") from None
    wanted = None if topics is None else set(topics)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    decoders: dict[int, Callable[[bytes], Any] | None] = {}
    messages: dict[str, list[tuple[int, Any]]] = {}
    undecodable: dict[str, int] = {}
    metadata: dict[str, dict[str, str]] = {}
    chan_meta: dict[str, dict[str, str]] = {}
    attachments: list[str] = []
    scenario_text: str | None = None
    footer = False
    problem = ""
    damaged = False
    records = 0
    seen = 0

    def decoder(ch: Channel) -> Callable[[bytes], Any] | None:
        if ch.message_encoding == "json":
            return json.loads
        schema = schemas.get(ch.schema_id)
        if ch.message_encoding == "protobuf" and schema is not None:
            try:
                return protobuf_decoder(schema)
            except Exception:  # a broken descriptor set: its messages are bad
                return None
        return None

    with f:
        head = f.read(8)
        if len(head) < 8 or not head.startswith(b"\x89MCAP"):
            raise InputError(f"{p}: not an MCAP file" + (" (empty)" if not head else ""))
        f.seek(0)
        reader = StreamReader(f, validate_crcs=True)
        try:
            for rec in reader.records:
                records += 1
                if isinstance(rec, Message):
                    seen += 1
                    ch = channels.get(rec.channel_id)
                    if ch is None or (wanted is not None and ch.topic not in wanted):
                        continue
                    if rec.channel_id not in decoders:
                        decoders[rec.channel_id] = decoder(ch)
                    decode = decoders[rec.channel_id]
                    try:
                        if decode is None:
                            raise ValueError("unknown encoding")
                        msg = decode(rec.data)
                    except Exception as exc:  # any decoding failure: counted
                        undecodable[ch.topic] = undecodable.get(ch.topic, 0) + 1
                        msg = Undecodable(f"{type(exc).__name__}: {exc}"[:200])
                    messages.setdefault(ch.topic, []).append((rec.log_time, msg))
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                    decoders.pop(rec.id, None)
                    chan_meta[rec.topic] = dict(rec.metadata)
                elif isinstance(rec, Attachment):
                    attachments.append(rec.name)
                    if rec.name == SCENARIO_ATTACHMENT:
                        scenario_text = rec.data.decode("utf-8", errors="replace")
                elif isinstance(rec, Metadata):
                    metadata[rec.name] = dict(rec.metadata)
                elif isinstance(rec, Footer):
                    footer = True
        except (
            McapError,
            EOFError,
            ValueError,
            OSError,
            struct.error,
            MemoryError,  # a chunk whose header claims more bytes than exist
            OverflowError,
        ) as exc:
            # a cut mid-record or mid-chunk, or a damaged record: keep what came before
            problem = f"{type(exc).__name__}: {exc}".strip().rstrip(":")[:300]
            damaged = _stopped_inside(f)
        except Exception as exc:  # zstd raises its own error type on a cut chunk
            if "zstd" not in type(exc).__module__.lower() and "Zstd" not in type(exc).__name__:
                raise
            problem = f"{type(exc).__name__}: {exc}"[:300]
            damaged = _stopped_inside(f)
    if records == 0:
        raise InputError(f"{p}: an MCAP file cut before its first record ({problem or 'empty'})")
    topic_schema = {
        ch.topic: schemas[ch.schema_id].name if ch.schema_id in schemas else ""
        for ch in channels.values()
    }
    return LogContent(
        path=str(p),
        scenario_text=scenario_text,
        metadata=metadata,
        schemas=topic_schema,
        channel_metadata=chan_meta,
        messages=messages,
        truncated=not footer,
        problem=problem if not footer else "",
        damaged=damaged and not footer,
        attachments=tuple(attachments),
        undecodable=undecodable,
        seen=seen,
    )
