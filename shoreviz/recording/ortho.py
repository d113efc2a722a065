"""Rerun recording of ``shoreviz ortho``: the INS and the corrected orthophotos with the chart line over each.

Entities: ``ortho/before`` and ``ortho/after`` (the orthophotos as JPEG, downscaled to at most
``max_px`` on the long side), ``ortho/before/chart`` and ``ortho/after/chart`` (the chart's lines in
those pixels, red), ``ortho/summary`` (a text log: resolution, CRS, the chart line's offset before).
Written to a temporary name beside the target and renamed once complete.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .stream import RecordingFile


def blueprint() -> rrb.Blueprint:
    """The two orthophotos side by side."""
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial2DView(origin="ortho/before", name="INS angles"),
                                        rrb.Spatial2DView(origin="ortho/after", name="corrected angles")),
                         collapse_panels=True)


def record_ortho(path: str | Path, before: np.ndarray, after: np.ndarray, lines_px: list[np.ndarray],
                 summary: str, max_px: int = 4096) -> None:
    """Write the recording (``before``/``after``: BGR orthophotos of one grid; ``lines_px``: its chart lines)."""
    h, w = before.shape[:2]
    f = min(1.0, max_px / max(h, w))
    with RecordingFile(path, "ortho", blueprint()) as rec:
        rec.set_time("step", sequence=0)
        for name, img in (("before", before), ("after", after)):
            small = cv2.resize(img, (max(1, round(w * f)), max(1, round(h * f))), interpolation=cv2.INTER_AREA) \
                if f < 1.0 else img
            ok, buf = cv2.imencode(".jpg", small, [cv2.IMWRITE_JPEG_QUALITY, 85])
            if ok:
                rec.log(f"ortho/{name}", rr.EncodedImage(contents=buf.tobytes(), media_type="image/jpeg"))
            strips = [((ln + 0.5) * f - 0.5).astype(np.float32) for ln in lines_px if len(ln) >= 2]
            rec.log(f"ortho/{name}/chart", rr.LineStrips2D(strips, colors=[(255, 40, 40)], radii=[1.0]))
        rec.log("ortho/summary", rr.TextLog(summary))
