"""The parsed-chart cache: a chart's shoreline, land and structures, parsed once, kept on disk.

Parsing an S-57 cell through GDAL (and extracting its shoreline) costs a few tenths of a
second, for every photo of a flight over the same cell. :mod:`shoreviz.sources.chart`
builds each result for the whole cell and asks this cache for it first; a photo then clips
the cached lines to its footprint.

* **Where**: ``$SHOREVIZ_CACHE_DIR`` if set, else the user's cache directory
  (``platformdirs.user_cache_dir("shoreviz")``, e.g. ``~/.cache/shoreviz`` on Linux), in
  its ``charts/`` folder. Processes that use the same folder share it (``batch`` workers).
* **Off**: ``SHOREVIZ_NO_CACHE=1`` (what ``shoreviz --no-cache`` sets) or
  :func:`set_enabled`.
* **Key**: the SHA-256 of the content of the chart file and of every file beside it with
  the same stem (S-57 update files ``.001``, ``.002`` ..., a shapefile's ``.dbf``/``.shx``/
  ``.prj``), the kind of result and the feature selection. An edited or updated cell has
  another key: it is never served stale. The file's path is not part of the key: a copy
  of a cell shares its entry.
* **Entries** are written atomically (temporary file + rename). Each holds the format,
  the shoreviz version and a SHA-256 of its body: a corrupt, truncated or foreign entry,
  or one written by another version, is rebuilt and overwritten, never trusted. Entries
  hold JSON and WKB only (no pickle): reading one never runs code.
* A cache folder that cannot be created or written is a one-line warning on stderr (once
  per process) and the run goes on without the cache.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import __version__

__all__ = ["CacheInfo", "cache_dir", "cached", "clear", "content_key", "enabled", "info", "set_enabled"]

ENV_DIR = "SHOREVIZ_CACHE_DIR"
ENV_OFF = "SHOREVIZ_NO_CACHE"
FORMAT = 1
"""Bumped when the layout of an entry changes (with the shoreviz version, part of every entry)."""
SUFFIX = ".svchart"
_MAGIC = b"SHOREVIZ-CHART-CACHE\n"

_enabled: bool | None = None  # None: decided by the environment
_warned: set[str] = set()
_lock = threading.Lock()
_hashes: dict[tuple[str, int, int], str] = {}  # (path, mtime_ns, size) -> SHA-256 of its content


def set_enabled(on: bool | None) -> None:
    """Turn the disk cache on or off for this process (None: back to the environment's choice)."""
    global _enabled
    _enabled = on


def enabled() -> bool:
    """Whether results are read from and written to the disk cache."""
    if _enabled is not None:
        return _enabled
    return os.environ.get(ENV_OFF, "").strip().lower() in ("", "0", "false", "no")


def cache_dir() -> Path:
    """The folder of the chart entries (it may not exist yet)."""
    env = os.environ.get(ENV_DIR, "").strip()
    if env:
        return Path(env).expanduser() / "charts"
    import platformdirs

    return Path(platformdirs.user_cache_dir("shoreviz", appauthor=False)) / "charts"


# --------------------------------------------------------------------------- keys


def _file_digest(path: Path) -> str:
    st = path.stat()
    memo = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    digest = _hashes.get(memo)
    if digest is None:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        digest = h.hexdigest()
        _hashes[memo] = digest
    return digest


def companions(path: str | os.PathLike) -> list[Path]:
    """The chart file and the files beside it that GDAL reads with it (same stem), by name."""
    p = Path(path)
    stem = p.name.split(".")[0].lower()
    try:
        siblings = [q for q in p.parent.iterdir() if q.name.split(".")[0].lower() == stem and q.is_file()]
    except OSError:
        siblings = []
    return sorted({p, *siblings}, key=lambda q: q.name)


def content_key(path: str | os.PathLike, kind: str, selection: object = None) -> str:
    """The cache key of one result: the content of the chart and its companions, ``kind``, ``selection``."""
    h = hashlib.sha256()
    main = Path(path)
    for q in companions(path):
        # the base cell by position (its name may differ in a copy), the others by their suffix
        label = "" if q == main else q.name[len(q.name.split(".")[0]):].lower()
        h.update(f"{label}:{_file_digest(q)}\n".encode())
    h.update(json.dumps([kind, selection], sort_keys=True, default=str).encode())
    return h.hexdigest()


# --------------------------------------------------------------------------- entries (JSON + WKB)


def _encode(value: Any, blobs: list[bytes]) -> Any:
    import shapely

    if isinstance(value, shapely.Geometry):
        blobs.append(shapely.to_wkb(value))
        return {"$g": len(blobs) - 1}
    if isinstance(value, dict):
        return {"$d": [[k, _encode(v, blobs)] for k, v in value.items()]}
    if isinstance(value, list | tuple):
        return [_encode(v, blobs) for v in value]
    if isinstance(value, float) and value != value:
        return {"$nan": True}
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if hasattr(value, "item"):  # a numpy scalar
        return _encode(value.item(), blobs)
    raise TypeError(f"chart cache: cannot store a {type(value).__name__}")


def _decode(value: Any, geoms: list) -> Any:
    if isinstance(value, list):
        return [_decode(v, geoms) for v in value]
    if isinstance(value, dict):
        if "$g" in value:
            return geoms[value["$g"]]
        if "$d" in value:
            return {k: _decode(v, geoms) for k, v in value["$d"]}
        if "$nan" in value:
            return float("nan")
        raise ValueError("unknown tag")
    return value


def dumps(value: Any, key: str, source: str) -> bytes:
    """One cache entry: magic, a header line (JSON), the body (JSON document, then the WKB blobs)."""
    blobs: list[bytes] = []
    doc = json.dumps(_encode(value, blobs), separators=(",", ":"), allow_nan=False).encode()
    body = doc + b"".join(blobs)
    header = {"format": FORMAT, "version": __version__, "key": key, "source": source,
              "doc_bytes": len(doc), "wkb_bytes": [len(b) for b in blobs],
              "sha256": hashlib.sha256(body).hexdigest()}
    return _MAGIC + json.dumps(header).encode() + b"\n" + body


def loads(data: bytes, key: str) -> Any:
    """The value of an entry; ValueError when it is corrupt, foreign or of another version."""
    if not data.startswith(_MAGIC):
        raise ValueError("not a shoreviz chart cache entry")
    end = data.find(b"\n", len(_MAGIC))
    if end < 0:
        raise ValueError("truncated header")
    header = json.loads(data[len(_MAGIC):end])
    if not isinstance(header, dict) or header.get("format") != FORMAT or header.get("version") != __version__:
        raise ValueError("written by another version")
    if header.get("key") != key:
        raise ValueError("another key")
    body = data[end + 1:]
    if hashlib.sha256(body).hexdigest() != header.get("sha256"):
        raise ValueError("checksum mismatch")
    n_doc = int(header["doc_bytes"])
    sizes = [int(s) for s in header["wkb_bytes"]]
    if n_doc + sum(sizes) != len(body):
        raise ValueError("wrong length")
    import numpy as np
    import shapely

    blobs, pos = [], n_doc
    for s in sizes:
        blobs.append(body[pos:pos + s])
        pos += s
    geoms = list(shapely.from_wkb(np.array(blobs, dtype=object))) if blobs else []
    return _decode(json.loads(body[:n_doc]), geoms)


# --------------------------------------------------------------------------- get or build


def _warn_once(folder: Path, exc: BaseException) -> None:
    with _lock:
        if str(folder) in _warned:
            return
        _warned.add(str(folder))
    reason = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
    sys.stderr.write(f"shoreviz: warning: chart cache {folder} cannot be written ({reason}); "
                     "going on without the cache\n")


def cached(path: str | os.PathLike, kind: str, selection: object, build: Callable[[], Any]) -> Any:
    """The cached value of ``build()`` for this chart content, kind and selection; built and stored when absent.

    Without the cache (off, or the chart's files cannot be read for the key) this is ``build()``.
    """
    if not enabled():
        return build()
    try:
        key = content_key(path, kind, selection)
    except OSError:
        return build()  # the reader names the file and the problem
    folder = cache_dir()
    entry = folder / key[:2] / f"{key}{SUFFIX}"
    try:
        data = entry.read_bytes()
    except OSError:
        data = None
    if data is not None:
        try:
            return loads(data, key)
        except Exception:
            pass  # corrupt or stale: rebuilt below, and overwritten
    value = build()
    try:
        _write(entry, dumps(value, key, str(path)))
    except OSError as e:
        _warn_once(folder, e)
    return value


def _write(entry: Path, data: bytes) -> None:
    entry.parent.mkdir(parents=True, exist_ok=True)
    import tempfile  # on a write only: a warm cache is read without it

    fd, tmp = tempfile.mkstemp(prefix=f".{entry.name}.", suffix=".tmp", dir=entry.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, entry)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# --------------------------------------------------------------------------- info and clear


@dataclass(frozen=True)
class CacheInfo:
    """What ``shoreviz cache info`` prints."""

    directory: str
    enabled: bool
    n_entries: int
    size_bytes: int

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {"directory": self.directory, "enabled": self.enabled, "n_entries": self.n_entries,
                "size_bytes": self.size_bytes}


def _entries(folder: Path) -> list[Path]:
    if not folder.is_dir():
        return []
    return [p for p in folder.glob(f"*/*{SUFFIX}") if p.is_file()]


def info() -> CacheInfo:
    """The cache folder, whether it is used, its entries and their total size."""
    folder = cache_dir()
    files = _entries(folder)
    size = 0
    for p in files:
        try:
            size += p.stat().st_size
        except OSError:
            pass
    return CacheInfo(str(folder), enabled(), len(files), size)


def clear() -> tuple[int, int]:
    """Remove every entry (and temporary file) of the cache folder; (entries removed, bytes freed)."""
    folder = cache_dir()
    n = size = 0
    if not folder.is_dir():
        return 0, 0
    for p in [*_entries(folder), *folder.glob(f"*/.*{SUFFIX}.*.tmp")]:
        try:
            s = p.stat().st_size
            p.unlink()
        except OSError:
            continue
        if p.suffix == SUFFIX:
            n += 1
        size += s
    for d in folder.iterdir():
        if d.is_dir():
            try:
                d.rmdir()
            except OSError:
                pass
    return n, size
