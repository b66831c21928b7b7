"""A run's output folder: its default name, its lock, and files that appear whole.

:func:`output_folder` makes the default folder from the scenario's name; :func:`output_lock`
keeps a second run out of a folder while one writes there. ``plan.json`` and
``summary.json`` go through a temporary file renamed into place (:func:`write_json`), the
logs are written under temporary names and renamed when the run ends (:class:`RunLogs`), so
a reader never sees half a file. Every failure is one :class:`~scenarios.errors.InputError`
line naming the file. :func:`tether.run.run` uses all of them.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from scenarios.errors import InputError
from tether.atomic import write_atomic

PLAN_FILE = "plan.json"
LOG_FILE = "run.mcap"
RRD_FILE = "run.rrd"
SUMMARY_FILE = "summary.json"


def check_writable(path: Path) -> None:
    """One line naming ``path`` if it cannot be written (a folder there, no permission);
    creates nothing."""
    if path.is_dir():
        raise InputError(f"--out: cannot write {path}: a folder is in the way")
    real = Path(os.path.realpath(path))  # through a link, to where the file would be
    if not real.exists() and not real.parent.is_dir():
        raise InputError(f"--out: cannot write {path}: {real.parent} is not a folder")
    if not os.access(real if real.exists() else real.parent, os.W_OK):
        raise InputError(f"--out: cannot write {path}: permission denied")


def same_file(a: Path, b: Path) -> bool:
    """``a`` and ``b`` are one file (the same inode: through a symlink or a hard link too);
    ``False`` when either does not exist."""
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return False


def check_not_input(option: str, outputs: list[Path], inputs: list[Path]) -> None:
    """One line naming ``option`` if any of ``outputs`` is one of ``inputs`` (the same file by
    inode): a command never writes over what it reads."""
    for out in outputs:
        for src in inputs:
            if same_file(out, src):
                same = "" if str(out) == str(src) else f" ({src}, the same file)"
                raise InputError(
                    f"{option}: {out} is this command's input{same}; writing it would destroy "
                    "it: choose another output"
                )


def write_json(path: Path, obj: Any) -> Path:
    """Write ``obj`` to ``path`` through a temporary file renamed into place (a reader sees
    the old file or the new one, never half of one); a full disk or a refused write is one
    line, and the old file stays."""
    return write_atomic(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def make_folder(out: Path, option: str = "--out") -> None:
    """Create the output folder ``out`` (and its parents); one line naming ``option`` when
    it cannot be: a file where the folder should be (or where one of its parents should be),
    a refused write."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise InputError(f"{option}: {out} is a file, not a folder") from None
    except NotADirectoryError:
        raise InputError(f"{option}: cannot create {out}: a part of its path is a file") from None
    except OSError as exc:
        raise InputError(f"{option}: cannot create {out}: {exc.strerror or exc}") from None


def output_folder(name: str, root: Path = Path("out")) -> Path:
    """The default output folder of a scenario named ``name``: ``root/<slug>``. The slug keeps
    letters, digits, ``.``, ``_`` and ``-`` (anything else becomes ``-``), drops leading dots
    and dashes and is at most 64 characters, so a name can never leave ``root`` (``..``,
    ``/abs/path``, ``../../x``) or hold a NUL; an empty slug is ``scenario``."""
    slug = re.sub(r"[^A-Za-z0-9._-]+", "-", name).lstrip(".-")[:64].rstrip(".-")
    return root / (slug or "scenario")


#: The output folder's lock file (held while a run writes there).
LOCK_FILE = ".tether-run.lock"


@contextlib.contextmanager
def output_lock(out: Path) -> Iterator[None]:
    """Hold ``out``'s lock for the run: a second run into the same folder is refused with one
    line (two would mix: one's plan beside the other's summary, a torn log). The lock is
    ``flock`` on :data:`LOCK_FILE`, which exists only while a run holds it (the kernel drops
    the lock with the process, so a killed run leaves at most an unlocked file behind, which
    the next run takes over)."""
    path = out / LOCK_FILE
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            raise InputError(f"--out: cannot lock {out}: {exc.strerror or exc}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
            os.close(fd)
            who = f" (process {holder})" if holder.isdigit() else ""
            raise InputError(
                f"--out: {out} is in use by another tether run or sweep{who}; "
                "wait for it to finish or choose another folder"
            ) from None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the holder removed the file as we opened it: take the new one
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        with contextlib.suppress(OSError):
            path.unlink()  # while still held: whoever opened it sees a removed file
        os.close(fd)


class RunLogs:
    """A run's log files (``run.mcap`` with its layouts, ``run.rrd``; ``None``: not
    written), written under temporary names beside them (:func:`partial_name`), and
    :meth:`settle`, which renames what was written into place once the run ended however it
    ended: a reader of ``run.mcap`` or ``run.rrd`` sees a finished file (the last run's, or
    this one's, closed with its end or an interrupted one), never one being written. A full
    disk or a refused write while a log is written is the log writer's one line; what it
    wrote is kept, under the final name."""

    def __init__(self, out: Path | None, mcap: bool, rrd: bool) -> None:
        self.final: dict[str, Path] = {}
        self.tmp: dict[str, Path | None] = {}  # None: not written (an earlier one is removed)
        if out is None:
            return
        from telemetry.layout import layout_path, lichtblick_path  # the viewers' layouts

        log, rec = out / LOG_FILE, out / RRD_FILE
        self.stale = remove_partials(out)
        for key, final, tmp, on in (
            ("mcap", log, partial_name(log), mcap),
            ("layout", layout_path(log), layout_path(partial_name(log)), mcap),
            ("lichtblick", lichtblick_path(log), lichtblick_path(partial_name(log)), mcap),
            ("rrd", rec, partial_name(rec), rrd),
        ):
            self.final[key] = final
            self.tmp[key] = tmp if on else None
            if on:  # left by a killed process that had this pid
                tmp.unlink(missing_ok=True)

    @property
    def mcap_tmp(self) -> Path | None:
        return self.tmp.get("mcap")

    @property
    def rrd_tmp(self) -> Path | None:
        return self.tmp.get("rrd")

    def public(self, text: str) -> str:
        """``text`` (a writer's error) naming the final files, not the temporary ones."""
        for key, tmp in self.tmp.items():
            if tmp is not None:
                text = text.replace(str(tmp), str(self.final[key]))
        return text

    def settle(self) -> dict[str, Path]:
        """Rename what was written into place, and remove an earlier run's log that this run
        did not replace (it must not stand beside this run's plan); the final paths of what
        exists."""
        done: dict[str, Path] = {}
        for key, tmp in self.tmp.items():
            final = self.final[key]
            try:
                if tmp is None or not tmp.exists():
                    final.unlink(missing_ok=True)
                    continue
                os.replace(tmp, final)
            except OSError as exc:
                raise InputError(
                    f"--out: cannot write {final}: {exc.strerror or exc}{self.kept()}"
                ) from None
            done[key] = final
        return done

    def kept(self) -> str:
        """What an error line adds about the files still under their temporary names (the
        folder refused to rename or remove them): ``"; what was written is kept as ... (the
        next run into DIR removes it)"``, or ``""`` when none is left."""
        left = [str(t) for t in self.tmp.values() if t is not None and t.exists()]
        if not left:
            return ""
        folder = next(iter(self.final.values())).parent
        return (
            f"; what was written is kept as {', '.join(left)} (the next run into {folder} "
            "removes it)"
        )


#: The marker in the names of the files a run is still writing (``.run.partial.<pid>.mcap``).
PARTIAL = ".partial."


def remove_partials(out: Path, stem: str = "run") -> list[Path]:
    """Remove the files an earlier run into ``out`` left under their temporary names (killed,
    or refused as it renamed them): those of ``stem`` (``run`` for ``run.mcap`` and
    ``run.rrd``, ``track`` for ``fly``'s ``track.npz``). The caller holds ``out``'s lock, so
    no run is writing them. The paths removed."""
    gone = []
    for p in sorted(out.glob(f".{stem}{PARTIAL}*")):
        with contextlib.suppress(OSError):
            p.unlink()
            gone.append(p)
    return gone


def partial_name(path: Path) -> Path:
    """The temporary name ``path`` is written under: hidden, beside it (the same file system,
    so the rename is atomic), with the writer's process id and ``path``'s suffix."""
    return path.with_name(f".{path.stem}{PARTIAL}{os.getpid()}{path.suffix}")
