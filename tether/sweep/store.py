"""A sweep's folder: ``sweep.json`` (its options), ``rows.csv`` and ``rows.parquet``.

``rows.csv`` is the journal: each row is appended as one line (one ``write``, flushed) the
moment its task completes, so a crash loses only the tasks in flight; a line torn by a kill
mid-write is cut off when the sweep resumes (and its task redone). ``rows.parquet`` holds
the same rows for analysis (pyarrow); it is rewritten to a temporary file and renamed into
place, never torn, and at most a few seconds behind the journal while the sweep runs (each
rewrite streams the old file's batches, and rewrites are spaced so they cost about 2% of
the sweep's time, or come every 8,192 rows, so memory holds a batch, never the sweep); it
is complete when the sweep ends, and rebuilt from the journal when a sweep resumes after a
crash.

Resume: :meth:`RowStore.open` reads the task ids already done; a folder holding a sweep
with other options is refused with one line, and so is a folder another sweep (or run) is
writing: the store holds the folder's lock (:func:`tether.outputs.output_lock`) until it is
closed, so two sweeps started with the same ``--out`` cannot both append every row.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from scenarios.errors import InputError
from tether.atomic import replacing, write_atomic
from tether.sweep.tasks import ROW_FIELDS, Row

MANIFEST = "sweep.json"
CSV_FILE = "rows.csv"
PARQUET_FILE = "rows.parquet"
_BATCH = 8_192

_ARROW = {"str": pa.string(), "int": pa.int64(), "float": pa.float64(), "bool": pa.bool_()}
#: Columns whose type is not the kind's: a seed is any integer in ``[0, 2**64)``.
_ARROW_BY_NAME = {"seed": pa.uint64()}
SCHEMA = pa.schema(
    [
        pa.field(
            f.name,
            _ARROW_BY_NAME.get(f.name, _ARROW[str(f.type).split(" ")[0]]),
            nullable=str(f.type) != "str",
        )
        for f in ROW_FIELDS
    ]
)
_KINDS = [str(f.type).split(" ")[0] for f in ROW_FIELDS]
NAMES = [f.name for f in ROW_FIELDS]


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)  # round-trips exactly
    return str(v)


def _value(text: str, kind: str) -> Any:
    """The value of a cell written by :func:`_cell`; ``ValueError`` for anything else (a
    hand-edited ``maybe`` is not a ``false``)."""
    if kind == "str":
        return text
    if text == "":
        return None
    if kind == "bool":
        if text not in ("true", "false"):
            raise ValueError(f"expected true or false, got {text!r}")
        return text == "true"
    if kind == "int":
        if not text.lstrip("-").isdigit():
            raise ValueError(f"expected an integer, got {text!r}")
        return int(text)
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"expected a number, got {text!r}") from None


def row_from_csv(cells: list[str]) -> Row:
    """The row of a journal line's cells; ``ValueError`` naming the column that does not
    read (or the count of cells, when it is not the columns')."""
    if len(cells) != len(NAMES):
        raise ValueError(f"{len(cells)} cells, expected {len(NAMES)}")
    values = {}
    for n, c, k in zip(NAMES, cells, _KINDS, strict=True):
        try:
            values[n] = _value(c, k)
        except ValueError as exc:
            raise ValueError(f"column {n}: {exc}") from None
    return Row(**values)


def rows_table(rows: list[Row]) -> pa.Table:
    cols = {n: [getattr(r, n) for r in rows] for n in NAMES}
    return pa.table(cols, schema=SCHEMA)


def table_rows(table: pa.Table) -> list[Row]:
    return [Row(**d) for d in table.select(NAMES).to_pylist()]


class RowStore:
    """Rows of one sweep folder, appended as they come; :meth:`done` says which tasks are."""

    def __init__(
        self,
        folder: Path,
        done: set[str],
        fresh_parquet: bool,
        lock: contextlib.ExitStack,
        created: tuple[Path, ...] = (),
    ) -> None:
        self.folder = folder
        self._lock = lock
        self._done = done
        #: what opening the store created (the folder last): what :meth:`close` removes
        #: with ``discard``, when no row was added
        self._created = created
        self._added = False
        self._pending: list[Row] = []
        self._csv = (folder / CSV_FILE).open("a", newline="", encoding="utf-8")
        self._writer = csv.writer(self._csv, lineterminator="\n")
        self._last_flush = time.monotonic()
        self._flush_cost = 0.0
        self.duplicates = 0
        self.write_s = 0.0  # time spent writing rows (the sweep's own overhead)
        if fresh_parquet:
            self._rebuild_parquet()

    # -- opening -------------------------------------------------------------------------

    @classmethod
    def open(cls, folder: Path, options: Mapping[str, Any]) -> RowStore:
        """Open ``folder`` for the sweep whose options are ``options`` (JSON-ready): new, or
        the same sweep resumed. Another sweep's folder is one line."""
        made = not os.path.lexists(folder)
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"--out: cannot create {folder}: {exc.strerror or exc}") from None
        from tether.outputs import output_lock

        lock = contextlib.ExitStack()  # the store holds it until close()
        try:
            lock.enter_context(output_lock(folder))  # refused (one line) while another holds it
            kept = {p.name for p in folder.iterdir()}
            done, fresh = _prepare(folder, options)
            store = cls(folder, done, fresh_parquet=fresh, lock=lock)
            new = [p for p in folder.iterdir() if p.name not in kept]  # the lock is in kept
            store._created = (*new, *((folder,) if made else ()))
            return store
        except BaseException:
            lock.close()
            raise

    # -- rows ----------------------------------------------------------------------------

    def done(self, task_id: str) -> bool:
        return task_id in self._done

    @property
    def count(self) -> int:
        return len(self._done)

    def add(self, row: Row) -> bool:
        """Append ``row`` (journal now, Parquet soon); a second row for a task is dropped
        (counted in :attr:`duplicates`) and ``False`` returned."""
        if row.task_id in self._done:
            self.duplicates += 1
            return False
        t0 = time.perf_counter()
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow([_cell(getattr(row, n)) for n in NAMES])
        self._csv.write(buf.getvalue())  # one line, one write
        self._csv.flush()
        self._done.add(row.task_id)
        self._added = True
        self._pending.append(row)
        now = time.monotonic()
        if len(self._pending) >= _BATCH or now - self._last_flush >= max(
            1.0, 50 * self._flush_cost
        ):
            self.flush()  # about 2% of the time, and never more than a batch held
        self.write_s += time.perf_counter() - t0
        return True

    def flush(self) -> None:
        """Bring ``rows.parquet`` up to date with the journal (atomic replace)."""
        if not self._pending:
            return
        t0 = time.perf_counter()
        new = rows_table(self._pending)
        path = self.folder / PARQUET_FILE

        def batches() -> Iterator[pa.RecordBatch]:
            if path.exists():
                yield from pq.ParquetFile(path).iter_batches(batch_size=_BATCH)
            yield from new.to_batches()

        _write_parquet(path, batches())
        self._pending = []
        self._flush_cost = time.perf_counter() - t0
        self._last_flush = time.monotonic()

    def close(self, discard: bool = False) -> None:
        """Bring the files up to date and release the folder. ``discard``: if no row was
        added since :meth:`open` (the sweep stopped before any task ended: an unreachable
        scheduler, a Ctrl-C), remove what opening created, so that nothing of this sweep
        (its manifest above all) stands in the way of another into the same folder."""
        t0 = time.perf_counter()
        remove = discard and not self._added
        try:
            self.flush()
        finally:
            with contextlib.suppress(OSError):
                os.fsync(self._csv.fileno())
            self._csv.close()
            try:
                if remove:
                    for path in self._created:
                        if path != self.folder:
                            with contextlib.suppress(OSError):
                                path.unlink()
            finally:
                self._lock.close()
            if remove and self.folder in self._created:
                with contextlib.suppress(OSError):
                    self.folder.rmdir()  # only if empty: nothing else is removed
        self.write_s += time.perf_counter() - t0

    def _rebuild_parquet(self) -> None:
        """``rows.parquet`` from the journal (after a crash left it behind)."""

        def batches() -> Iterator[pa.RecordBatch]:
            chunk: list[Row] = []
            for row in iter_csv(self.folder / CSV_FILE):
                chunk.append(row)
                if len(chunk) >= _BATCH:
                    yield from rows_table(chunk).to_batches()
                    chunk = []
            yield from rows_table(chunk).to_batches()

        _write_parquet(self.folder / PARQUET_FILE, batches())


def iter_csv(path: Path) -> Iterator[Row]:
    """The rows of the journal at ``path``, one per task: a second line for a task already
    read is dropped (the first stands, as the store never appends one). A line that does not
    read is one line naming the file and the line."""
    seen: set[str] = set()
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is not None and header != NAMES:
                raise InputError(f"{path}: not a Tether sweep's rows (its columns differ)")
            for cells in reader:
                try:
                    row = row_from_csv(cells)
                except ValueError as exc:
                    raise InputError(
                        f"{path}: line {reader.line_num}: {exc} (not a line this sweep "
                        "wrote: mend or remove it)"
                    ) from None
                if row.task_id in seen:
                    continue
                seen.add(row.task_id)
                yield row
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{path}: unreadable ({exc})") from None


def read_rows(folder: Path) -> list[Row]:
    """Every row of a finished sweep folder (from ``rows.parquet``)."""
    path = folder / PARQUET_FILE
    if not path.exists():
        raise InputError(f"{path}: no such file (run the sweep first)")
    try:
        return table_rows(pq.read_table(path))
    except (OSError, pa.ArrowException) as exc:
        raise InputError(f"{path}: not a readable sweep table ({exc})") from None


def first_difference(old: Mapping[str, Any], new: Mapping[str, Any]) -> str:
    """``""`` if equal, else the first option that differs, as ``name: was A, now B``."""
    for key in sorted(set(old) | set(new)):
        if old.get(key) != new.get(key):
            return f"{key}: was {_short(old.get(key))}, now {_short(new.get(key))}"
    return ""


def _short(v: Any) -> str:
    text = json.dumps(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _repair_journal(path: Path) -> set[str]:
    """The task ids in ``path``, after cutting off a torn last line (a kill mid-write)."""
    if not path.exists():
        return set()
    data = path.read_bytes()
    cut = data.rfind(b"\n") + 1
    if cut < len(data):
        with path.open("r+b") as fh:
            fh.truncate(cut)
    done: set[str] = set()
    if cut == 0:
        path.write_text(",".join(NAMES) + "\n", encoding="utf-8")
        return done
    for row in iter_csv(path):
        done.add(row.task_id)
    return done


def _parquet_ids(path: Path) -> set[str] | None:
    """The task ids in ``rows.parquet`` (empty when there is none), ``None`` when it does not
    read as this sweep's table (damaged, another schema): rebuilt from the journal."""
    if not path.exists():
        return set()
    try:
        if not pq.read_schema(path).equals(SCHEMA, check_metadata=False):
            return None
        ids = pq.read_table(path, columns=["task_id"]).column(0).to_pylist()
    except (OSError, pa.ArrowException):
        return None
    return set(ids) if len(set(ids)) == len(ids) else None


def _write_parquet(path: Path, batches: Iterator[pa.RecordBatch]) -> None:
    try:
        with replacing(path) as tmp, pq.ParquetWriter(tmp, SCHEMA) as w:
            pending: list[pa.RecordBatch] = []
            size = 0
            for b in batches:
                pending.append(b)
                size += b.num_rows
                if size >= _BATCH:
                    w.write_table(pa.Table.from_batches(pending, SCHEMA))
                    pending, size = [], 0
            if pending or size == 0:
                w.write_table(pa.Table.from_batches(pending, SCHEMA))
    except OSError as exc:
        raise InputError(f"--out: cannot write {path}: {exc.strerror or exc}") from None


def _prepare(folder: Path, options: Mapping[str, Any]) -> tuple[set[str], bool]:
    """Check or write ``folder``'s manifest and repair its journal: the task ids done, and
    whether ``rows.parquet`` must be rebuilt from the journal."""
    manifest = folder / MANIFEST
    csv_path = folder / CSV_FILE
    if manifest.exists():
        try:
            old = json.loads(manifest.read_text(encoding="utf-8"))["options"]
        except (OSError, ValueError, KeyError, TypeError):
            raise InputError(f"--out: {manifest} is not a sweep's manifest") from None
        diff = first_difference(old, dict(options))
        if diff:
            raise InputError(
                f"--out: {folder} holds a sweep with other options ({diff}); "
                "use another --out or remove the folder"
            )
    elif csv_path.exists() and csv_path.stat().st_size > 0:
        raise InputError(f"--out: {folder} has {CSV_FILE} but no {MANIFEST}")
    else:
        write_atomic(manifest, json.dumps({"version": 1, "options": options}, indent=2) + "\n")
    done = _repair_journal(csv_path)
    if not done and not csv_path.exists():
        csv_path.write_text(",".join(NAMES) + "\n", encoding="utf-8")
    return done, _parquet_ids(folder / PARQUET_FILE) != done
