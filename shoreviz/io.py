"""Atomic file output: nothing a user gave is overwritten half-way.

Every file shoreviz writes goes through this module: atomic, with normal permissions, no
orphans, one run per output folder (docs/long-runs.md):

* :class:`AtomicFile` / :func:`atomic_write_bytes`: the data goes to a temporary file beside
  the target, named ``.<name>.shoreviz-<host>-<pid>-<random>.tmp``, which is renamed over the
  target once complete, or removed. The temporary file is created with mode ``0o666`` minus
  the umask (what ``open(path, "w")`` gives), or with the mode of the file it replaces.
* Any ``OSError`` while writing (a full disk, a quota, a read-only or forbidden folder)
  becomes an :class:`~shoreviz.errors.OutputError`: one line naming the folder and the
  file, exit code 5.
* :func:`remove_orphans`: the temporary files that interrupted runs left in a folder. The
  host and process id in the name tell a live writer's file from an orphan.
* :func:`run_lock`: one run at a time in an output folder (``<folder>/.shoreviz.lock``, an
  OS lock plus the owner's pid, host, command and start time); the second run waits or is
  refused with a message naming the first (:class:`~shoreviz.errors.FolderBusyError`, exit
  code 6). The OS drops the lock of a process that dies, so a stale lock never blocks; a
  clean end removes the file.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import secrets
import socket
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from .errors import FolderBusyError, OutputError

#: the marker of shoreviz's temporary files: ``.<name>.shoreviz-<host>-<pid>-<8 hex>.tmp``
TEMP_MARK = "shoreviz"
_TEMP_RE = re.compile(r"^\.(?P<name>.+)\.shoreviz-(?P<host>[A-Za-z0-9-]+)-(?P<pid>\d+)-[0-9a-f]{8}\.tmp$")
#: the names of older versions (``.<name>.<8 characters>.tmp``, no owner): removed once this old
_LEGACY_RE = re.compile(r"^\.(?P<name>.+)\.[A-Za-z0-9_]{8}\.tmp$")
#: a temporary file of another host (whose processes cannot be checked) is an orphan once it
#: has not changed for this long
STALE_AFTER_S = 3600.0
LOCK_NAME = ".shoreviz.lock"

_REASONS = {errno.ENOSPC: "no space left on device", errno.EDQUOT: "disk quota exceeded",
            errno.EROFS: "read-only file system", errno.EACCES: "permission denied",
            errno.EPERM: "operation not permitted", errno.EFBIG: "file too large"}


def host_name() -> str:
    """This machine's name as it appears in temporary-file names and locks (letters, digits, '-')."""
    return re.sub(r"[^A-Za-z0-9-]", "-", socket.gethostname().split(".")[0]) or "host"


def output_error(err: OSError, path: str | Path, what: str | None = None) -> OutputError:
    """The one-line :class:`OutputError` of ``err`` raised while writing ``path``."""
    p = Path(path)
    reason = _REASONS.get(err.errno or 0) or err.strerror or str(err)
    return OutputError(f"{p.parent}: cannot write {what or p.name}: {reason}")


# --------------------------------------------------------------------------- atomic files
def temp_path(path: str | Path) -> Path:
    """A new temporary name beside ``path``, owned by this process (see :data:`TEMP_MARK`)."""
    p = Path(path)
    return p.with_name(f".{p.name}.{TEMP_MARK}-{host_name()}-{os.getpid()}-{secrets.token_hex(4)}.tmp")


class AtomicFile:
    """``path``, being written: :meth:`write` the data, then :meth:`commit` (rename into place)
    or :meth:`discard`. As a context manager it commits when the block ends normally and
    discards when it raises. Errors are :class:`OutputError`."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            try:
                mode = self.path.stat().st_mode & 0o7777  # replacing a file keeps its mode
            except FileNotFoundError:
                mode = None
            self.tmp = temp_path(self.path)
            self._fd: int | None = os.open(self.tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
                                           | getattr(os, "O_BINARY", 0), 0o666)  # the umask applies
            if mode is not None:
                os.chmod(self.tmp, mode)
        except OSError as e:
            self._close_fd()
            raise output_error(e, self.path) from e

    def _close_fd(self) -> None:
        fd, self._fd = getattr(self, "_fd", None), None
        if fd is not None:
            os.close(fd)

    def write(self, data: bytes) -> None:
        """Append ``data`` to the temporary file (the file is removed if it cannot be written)."""
        if self._fd is None:
            raise ValueError(f"{self.path}: written after commit or discard")
        view = memoryview(data)
        try:
            while view:
                view = view[os.write(self._fd, view):]
        except OSError as e:
            self.discard()
            raise output_error(e, self.path) from e

    def commit(self) -> None:
        """Close the temporary file and rename it over the target."""
        try:
            self._close_fd()
            os.replace(self.tmp, self.path)
        except OSError as e:
            self.discard()
            raise output_error(e, self.path) from e

    def discard(self) -> None:
        """Close and remove the temporary file (the target is untouched)."""
        with contextlib.suppress(OSError):
            self._close_fd()
        with contextlib.suppress(OSError):
            self.tmp.unlink(missing_ok=True)

    def __enter__(self) -> AtomicFile:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.discard()


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename."""
    f = AtomicFile(path)
    try:
        f.write(data)
    except BaseException:
        f.discard()
        raise
    f.commit()


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically (see :func:`atomic_write_bytes`)."""
    atomic_write_bytes(path, text.encode("utf-8"))


# --------------------------------------------------------------------------- orphans
def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` of this machine is running."""
    if pid <= 0:
        return False
    if sys.platform == "win32":  # pragma: no cover - no os.kill(pid, 0) there
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a killed process not yet reaped (a zombie) still answers kill(pid, 0): it writes nothing more
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    return stat[stat.rfind(")") + 2:][:1] not in ("Z", "X")


def is_orphan(path: Path, now: float | None = None) -> bool:
    """Whether ``path`` is a shoreviz temporary file whose writer is gone: its process (on this
    host) is not running, or (another host, or an older version's name) it has not changed for
    :data:`STALE_AFTER_S`."""
    m = _TEMP_RE.match(path.name)
    if m is not None and m["host"] == host_name():
        return int(m["pid"]) != os.getpid() and not pid_alive(int(m["pid"]))
    if m is None and _LEGACY_RE.match(path.name) is None:
        return False  # not ours
    try:
        age = (time.time() if now is None else now) - path.stat().st_mtime
    except OSError:
        return False
    return age > STALE_AFTER_S


def remove_orphans(*folders: str | Path) -> list[Path]:
    """Remove the orphaned temporary files (:func:`is_orphan`) directly in ``folders``; the removed paths."""
    removed = []
    for folder in map(Path, folders):
        try:
            entries = [p for p in folder.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp")]
        except OSError:
            continue
        for p in entries:
            if p.is_file() and is_orphan(p):
                with contextlib.suppress(OSError):
                    p.unlink()
                    removed.append(p)
    return removed


# --------------------------------------------------------------------------- one run per folder
@dataclass(frozen=True)
class LockOwner:
    """Who holds (or held) a folder's run lock."""

    pid: int
    host: str
    command: str
    started_utc: str

    def describe(self) -> str:
        """For messages: ``shoreviz batch ... (pid 123 on host, since 2026-12-18 02:41:00 UTC)``."""
        return f"{self.command} (pid {self.pid} on {self.host}, since {self.started_utc})"

    def alive(self) -> bool | None:
        """Whether the owner's process runs (None: another host, it cannot be checked)."""
        return pid_alive(self.pid) if self.host == host_name() else None


def _read_owner(fd: int) -> LockOwner | None:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        data = json.loads(os.read(fd, 65536) or b"null")
        return LockOwner(int(data["pid"]), str(data["host"]), str(data["command"]), str(data["started_utc"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _try_flock(fd: int) -> bool | None:
    """Take the OS lock without waiting: True, False (held by another process), None (not supported)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows: the owner record alone decides
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except BlockingIOError:
        return False
    except OSError as e:
        if e.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
            return None  # e.g. an NFS mount without lock support
        raise


@dataclass(frozen=True)
class RunLock:
    """A folder's run lock, held: ``stale`` is the owner of an earlier run that died holding it."""

    path: Path
    owner: LockOwner
    stale: LockOwner | None


@contextlib.contextmanager
def run_lock(folder: str | Path, command: str, wait: bool = False,
             on_wait: Callable[[LockOwner | None], None] = lambda owner: None,
             poll_s: float = 0.5) -> Iterator[RunLock]:
    """Hold ``<folder>/.shoreviz.lock`` for the block (one run at a time in ``folder``).

    Held by a live run: with ``wait``, ``on_wait(owner)`` is called once and the lock is tried
    again every ``poll_s`` seconds; without, :class:`FolderBusyError` names the owner. A lock
    left by a process that died is taken over (the OS released it; ``RunLock.stale`` names
    that run). A clean end removes the file; a run that was killed leaves it, with its owner.
    """
    path = Path(folder) / LOCK_NAME
    try:
        Path(folder).mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise output_error(e, path) from e
    told = False
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o666)
        except OSError as e:
            raise output_error(e, path) from e
        try:
            got = _try_flock(fd)
            if got and not _same_file(fd, path):  # the holder removed the file as we opened it: again
                os.close(fd)
                continue
            previous = _read_owner(fd)
            if got is None:  # no OS lock: the owner record decides (a live or unknown owner holds it)
                got = previous is None or previous.alive() is False
        except BaseException:
            os.close(fd)
            raise
        if got:
            break
        os.close(fd)
        if not wait:
            who = previous.describe() if previous is not None else "another run (owner unknown)"
            raise FolderBusyError(f"{folder}: in use by {who}; wait for it to finish, add --wait to start "
                                  "after it, or choose another output folder")
        if not told:
            on_wait(previous)
            told = True
        time.sleep(poll_s)
    try:
        me = LockOwner(os.getpid(), host_name(), command, datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC"))
        try:
            os.ftruncate(fd, 0)
            os.lseek(fd, 0, os.SEEK_SET)
            os.write(fd, (json.dumps(me.__dict__) + "\n").encode())
        except OSError as e:
            raise output_error(e, path) from e
        stale = previous if previous is not None and (previous.pid, previous.host) != (me.pid, me.host) else None
        try:
            yield RunLock(path, me, stale)
        finally:
            with contextlib.suppress(OSError):
                path.unlink()  # a clean end: no lock file (removed while held, so that no one locks a removed file)
    finally:
        os.close(fd)


def _same_file(fd: int, path: Path) -> bool:
    try:
        a, b = os.fstat(fd), os.stat(path)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def remove_orphans_beside(*paths: str | Path | None) -> list[Path]:
    """:func:`remove_orphans` in the folders of the output files ``paths`` (None and ``-`` skipped)."""
    folders = {Path(p).parent for p in paths if p is not None and str(p) != "-"}
    return remove_orphans(*sorted(folders))
