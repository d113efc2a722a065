"""Projection centres as export records: ``positions.json`` (of ``shoreviz positions --out``) -> :class:`PhotoRecord`.

``centres="at"``: the aerial triangulation's centres and angles; ``"gnss"``: the GNSS centres with the
lever arm, and the gimbal angles (the paper's convention, from DJI's). Both in WGS84 with
ellipsoidal heights, as ``positions.json`` holds them. The file has no camera: orthority needs
``camera`` (with the image size).
"""

from __future__ import annotations

import json
from pathlib import Path

from ..cameras.frame import FrameCamera
from ..errors import InputError
from ..export.formats import PhotoRecord

CENTRES = ("at", "gnss")


def is_positions_file(data: object) -> bool:
    """Whether parsed JSON is ``positions.json`` (and not a drone result)."""
    return isinstance(data, dict) and "model_format" in data and isinstance(data.get("photos"), list)


def read_positions_records(path: str | Path, centres: str = "at", camera: FrameCamera | None = None,
                           plane_height_m: float | None = None) -> list[PhotoRecord]:
    """Export records of a ``positions.json``: every photo with status ``ok``."""
    if centres not in CENTRES:
        raise InputError(f"--centres must be one of {', '.join(CENTRES)}, not {centres!r}")
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise InputError(f"{p}: cannot read positions.json ({e.__class__.__name__})") from None
    if not is_positions_file(data):
        raise InputError(f"{p}: not the positions.json of `shoreviz positions --out`")
    out = []
    for ph in data["photos"]:
        llh = ph.get(f"{centres}_lat_lon_h")
        ang = ph.get("at_deg" if centres == "at" else "gimbal_deg")
        if not llh or any(v is None for v in llh):
            out.append(PhotoRecord(str(ph.get("photo")), "ok", None, None, None, source=str(p), note="no centre"))
            continue
        acc = None
        if centres == "gnss" and ph.get("rtk_std_m") and all(v is not None for v in ph["rtk_std_m"]):
            s = ph["rtk_std_m"]
            acc = (float((s[0] ** 2 + s[1] ** 2) ** 0.5), float(s[2]))
        out.append(PhotoRecord(
            photo=str(ph["photo"]), status="ok", lat_deg=float(llh[0]), lon_deg=float(llh[1]), h_m=float(llh[2]),
            angles_deg=None if not ang or any(v is None for v in ang) else (float(ang[0]), float(ang[1]),
                                                                             float(ang[2])),
            camera=camera, plane_height_m=plane_height_m, accuracy_m=acc, source=str(p)))
    return out
