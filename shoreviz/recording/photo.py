"""The photo and the edges as the recording shows them, at the least cost to the run.

When the edges were found in the photo's own pixels (the default method, a DewarpFlag = 1
photo, a lens without distortion) the photo file *is* the picture under the overlays: its
bytes are logged as they are (colour, full resolution, no decode or encode). Only when the
pipeline undistorted the photo does the recording need a new picture; it is made from the
file in colour (decode, undistort, JPEG) in a background thread, off the critical path.

The per-iteration layers are logged in order by one worker thread (:meth:`Background.serial`),
so the search does not wait for their projection and serialisation either.

The edge pixels are logged as points (``rr.Points2D``, evenly thinned) from a background
thread as well: points keep a constant on-screen size, so one-pixel edges stay visible when
the viewer shows a 20 MP photo at a fifth of its size (a mask image would be minified away).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np

#: JPEG and PNG files are logged as they are; other formats are decoded and re-encoded.
MEDIA_TYPES = {b"\xff\xd8\xff": "image/jpeg", b"\x89PNG\r\n\x1a\n": "image/png"}
#: a file larger than this is re-encoded (keeps a recording of a 20 MP photo under 15 MB)
MAX_ORIGINAL_BYTES = 11_000_000


def shows_file_pixels(camera, edge_map) -> bool:
    """Whether the edge map's pixels are the photo file's pixels (no undistortion applied)."""
    return not (edge_map.undistorted and camera.has_distortion and not camera.image_is_undistorted)


def original_photo(path: str | Path, max_bytes: int = MAX_ORIGINAL_BYTES) -> tuple[bytes, str] | None:
    """(file bytes, media type) when the file can be logged as it is, else None."""
    p = Path(path)
    try:
        if p.stat().st_size > max_bytes:
            return None
        data = p.read_bytes()
    except OSError:
        return None
    for magic, media_type in MEDIA_TYPES.items():
        if data.startswith(magic):
            return data, media_type
    return None


def encoded_photo(path: str | Path, camera, undistort: bool, jpeg_quality: int = 70) -> bytes | None:
    """The photo in colour as JPEG bytes, undistorted with ``camera`` when ``undistort``
    (the same maps as the edge step); None if the file cannot be decoded."""
    from ..matcher.edges import undistort_image

    data = np.fromfile(str(path), dtype=np.uint8)
    img = cv2.imdecode(data, cv2.IMREAD_COLOR | cv2.IMREAD_IGNORE_ORIENTATION) if data.size else None
    if img is None:
        return None
    if undistort:
        img, _ = undistort_image(img, camera)
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
    return buf.tobytes() if ok else None


def edge_points(edges: np.ndarray, n_max: int) -> np.ndarray:
    """(N, 2) float32 x, y of the edge pixels, evenly thinned to at most ``n_max``."""
    nz = cv2.findNonZero(edges)  # (N, 1, 2) x, y: ~10x faster than np.nonzero here
    pts = nz.reshape(-1, 2).astype(np.float32) if nz is not None else np.zeros((0, 2), np.float32)
    if len(pts) > n_max:
        pts = pts[:: int(np.ceil(len(pts) / n_max))]
    return pts


class Background:
    """Work run in daemon threads and joined before the recording is closed.

    An exception in a job is kept and re-raised by :meth:`join`, so a recording is never
    finished silently without a layer it should hold.
    """

    def __init__(self) -> None:
        self._threads: list[threading.Thread] = []
        self._errors: list[BaseException] = []
        self._serial: ThreadPoolExecutor | None = None
        self._pending: list[Future] = []

    def serial(self, job: Callable[[], None]) -> None:
        """Run ``job()`` in the one worker thread that runs such jobs in the order given
        (per-iteration logging: the recording's time is per thread)."""
        if self._serial is None:
            self._serial = ThreadPoolExecutor(1, thread_name_prefix="shoreviz-recording-serial")
        self._pending.append(self._serial.submit(job))

    def drain(self, raise_errors: bool = True) -> None:
        """Wait for the serial jobs given so far."""
        pending, self._pending = self._pending, []
        for f in pending:
            e = f.exception()
            if e is not None and raise_errors:
                raise e

    def start(self, job: Callable[[], None], name: str) -> None:
        """Run ``job()`` in a new thread."""
        def run():
            try:
                job()
            except BaseException as e:  # noqa: BLE001 - handed to join()
                self._errors.append(e)

        t = threading.Thread(target=run, name=f"shoreviz-recording-{name}", daemon=True)
        t.start()
        self._threads.append(t)

    def join(self, raise_errors: bool = True) -> None:
        """Wait for every job; re-raise the first job's exception if any."""
        self.drain(raise_errors)
        if self._serial is not None:
            self._serial.shutdown(wait=True)
            self._serial = None
        for t in self._threads:
            t.join()
        self._threads = []
        errors, self._errors = self._errors, []
        if errors and raise_errors:
            raise errors[0]
