"""One recording file, written atomically: complete (footer written) or absent.

A :class:`RecordingFile` saves an explicit ``rr.RecordingStream`` to a temporary file beside
the target; :meth:`RecordingFile.close` writes the footer and renames it into place, or drops
it. As a context manager it keeps the file when the block ends normally and drops it when the
block raises.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb

APP_ID = "shoreviz"


class RecordingFile:
    """A recording being written to ``path`` (see the module docstring)."""

    def __init__(self, path: str | Path, name: str, blueprint: rrb.Blueprint | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tag = uuid.uuid4().hex[:8]
        self.tmp = self.path.with_name(f".{self.path.name}.{tag}.tmp")
        self.rec = rr.RecordingStream(APP_ID, recording_id=f"{name}-{tag}")
        self.rec.save(self.tmp, default_blueprint=blueprint)
        self.closed = False

    def close(self, keep: bool = True) -> None:
        """Write the footer and move the file into place (``keep``), or drop it."""
        if self.closed:
            return
        self.closed = True
        if keep:
            self.rec.flush()
        self.rec.disconnect()
        if keep:
            os.replace(self.tmp, self.path)
        else:
            self.tmp.unlink(missing_ok=True)

    def __enter__(self) -> rr.RecordingStream:
        return self.rec

    def __exit__(self, exc_type: object, *exc: object) -> None:
        self.close(keep=exc_type is None)
