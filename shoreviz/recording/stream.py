"""One recording file, written atomically: complete (footer written) or absent.

A :class:`RecordingFile` streams an explicit ``rr.RecordingStream`` into memory (Rerun's
binary stream) and, on :meth:`RecordingFile.close`, writes it, footer included, through
:class:`shoreviz.io.AtomicFile`: to a temporary file beside the target (created when the
recording starts, so that the folder shows a recording in progress) that is renamed into
place, or dropped. As a context manager it keeps the file when the block ends normally and
drops it when the block raises.

Why not ``rr.RecordingStream.save``: its file sink writes from a thread of its own, and on a
full disk it only logs the error, and its flush and disconnect then wait forever (rerun
0.41). Written from Python, a full disk, a quota or a read-only folder is an
:class:`~shoreviz.errors.OutputError` naming the file, and nothing is left behind. The cost
is the recording's size in memory until it is closed (under 15 MB for a 20 MP photo).
"""

from __future__ import annotations

from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb

from ..io import AtomicFile

APP_ID = "shoreviz"


class RecordingFile:
    """A recording being written to ``path`` (see the module docstring)."""

    def __init__(self, path: str | Path, name: str, blueprint: rrb.Blueprint | None = None):
        self.path = Path(path)
        self._out = AtomicFile(self.path)
        self.tmp = self._out.tmp
        self.rec = rr.RecordingStream(APP_ID, recording_id=f"{name}-{self.tmp.name.rsplit('-', 1)[-1][:8]}")
        self._stream = rr.binary_stream(recording=self.rec)
        if blueprint is not None:
            self.rec.send_blueprint(blueprint, make_active=False, make_default=True)
        self.closed = False

    def close(self, keep: bool = True) -> None:
        """Write the recording (footer included) and move it into place (``keep``), or drop it."""
        if self.closed:
            return
        self.closed = True
        try:
            data = self._stream.read(flush=True) if keep else None
            self.rec.disconnect()
        except BaseException:
            self._out.discard()
            raise
        if not keep:
            self._out.discard()
            return
        if data:
            self._out.write(data)  # an OutputError removes the temporary file
        self._out.commit()

    def __enter__(self) -> rr.RecordingStream:
        return self.rec

    def __exit__(self, exc_type: object, *exc: object) -> None:
        self.close(keep=exc_type is None)
