"""Per-photo pose files (``--poses FILE``): position and angles of photos without DJI XMP
(video frames, fixed cameras, other drones).

A CSV with a header; one row per photo, matched by file name. Columns (others are ignored):

* the name: ``photo``, ``name``, ``frame``, ``filename`` or ``image``;
* the position: ``lat_deg``, ``lon_deg`` (WGS84) and one height column: ``alt_m`` (the
  height's datum unstated), or ``height_<datum>_m`` / ``alt_<datum>_m``, which names it
  (``height_ahd_m``, ``height_navd88_m``, ``height_ellipsoidal_m``);
* the angles, in a stated convention: an optional ``convention`` column (``paper``, ``dji`` or
  ``ats``; by default ``paper`` for yaw/pitch/roll columns and ``ats`` for azimuth/tilt/swing):

  - ``paper``: ``yaw_deg, pitch_deg, roll_deg`` in the project's convention (pitch 0 = nadir);
  - ``dji``: ``yaw_deg, pitch_deg, roll_deg`` as DJI gimbal angles (pitch -90 = nadir);
  - ``ats``: ``azimuth_deg, tilt_deg, swing_deg`` (azimuth of the optical axis from true
    north, tilt from the nadir, swing about the optical axis; see
    :func:`shoreviz.geo.frames.camera_from_ats`).

The shared truth files (``truth.csv``) are pose files as they stand.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..geo.frames import angles_from_camera_rotation, camera_from_ats, paper_from_dji

__all__ = ["ANGLE_CONVENTIONS", "PoseRow", "check_poses_cover", "read_poses"]

ANGLE_CONVENTIONS = ("paper", "dji", "ats")
_NAME_COLUMNS = ("photo", "name", "frame", "filename", "image")
_HEIGHT = re.compile(r"^(?:height|alt)_(?P<datum>[a-z0-9]+)_m$")


@dataclass(frozen=True)
class PoseRow:
    """One photo's pose from a pose file: angles in the paper's convention."""

    name: str
    lat_deg: float
    lon_deg: float
    alt_m: float
    height_datum: str | None  # named by the height column, e.g. "ahd"; None for alt_m
    yaw_deg: float
    pitch_deg: float
    roll_deg: float


def _column(p: Path, fields: list[str], options: tuple[str, ...], what: str) -> str:
    found = [c for c in options if c in fields]
    if not found:
        raise InputError(f"{p}: the pose file has no {what} column ({' or '.join(options)})")
    return found[0]


def _height_column(p: Path, fields: list[str]) -> tuple[str, str | None]:
    if "alt_m" in fields:
        return "alt_m", None
    named = [(c, m.group("datum")) for c in fields if (m := _HEIGHT.match(c))]
    if len(named) != 1:
        raise InputError(f"{p}: the pose file needs one height column: alt_m, or height_<datum>_m such as "
                         f"height_ahd_m ({'found ' + ', '.join(c for c, _ in named) if named else 'none found'})")
    return named[0]


def _paper_angles(p: Path, line: int, convention: str, a: tuple[float, float, float]) -> tuple[float, float, float]:
    if convention == "paper":
        return a
    if convention == "dji":
        yaw, pitch, roll, _flipped = paper_from_dji(*a)
        return yaw, pitch, roll
    if convention == "ats":
        return angles_from_camera_rotation(camera_from_ats(*a))
    raise InputError(f"{p}, line {line}: unknown angle convention {convention!r} (one of "
                     f"{', '.join(ANGLE_CONVENTIONS)})")


def read_poses(path: str | Path) -> dict[str, PoseRow]:
    """{photo file name: pose} of a pose file; InputError naming the file and line on a bad one."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{p}: cannot read the pose file ({e.__class__.__name__})") from None
    reader = csv.DictReader(io.StringIO(text))
    fields = [f.strip() for f in (reader.fieldnames or [])]
    reader.fieldnames = fields
    name_col = _column(p, fields, _NAME_COLUMNS, "photo name")
    height_col, datum = _height_column(p, fields)
    for c in ("lat_deg", "lon_deg"):
        _column(p, fields, (c,), c)
    ats = all(c in fields for c in ("azimuth_deg", "tilt_deg", "swing_deg"))
    ypr = all(c in fields for c in ("yaw_deg", "pitch_deg", "roll_deg"))
    if not (ats or ypr):
        raise InputError(f"{p}: the pose file needs angle columns yaw_deg, pitch_deg, roll_deg or "
                         "azimuth_deg, tilt_deg, swing_deg")
    rows: dict[str, PoseRow] = {}
    for row in reader:
        line = reader.line_num
        convention = (row.get("convention") or "").strip().lower() or ("paper" if ypr else "ats")
        cols = ("azimuth_deg", "tilt_deg", "swing_deg") if convention == "ats" else ("yaw_deg", "pitch_deg",
                                                                                      "roll_deg")
        try:
            lat, lon, alt = (float(row[c]) for c in ("lat_deg", "lon_deg", height_col))
            a = tuple(float(row[c]) for c in cols)
        except (TypeError, ValueError, KeyError):
            raise InputError(f"{p}, line {line}: position, height and angles must be numbers") from None
        if not all(math.isfinite(x) for x in (lat, lon, alt, *a)) or not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise InputError(f"{p}, line {line}: a position, height or angle is out of range")
        name = Path((row.get(name_col) or "").strip()).name
        if not name:
            raise InputError(f"{p}, line {line}: no photo name")
        if name in rows:
            raise InputError(f"{p}, line {line}: a second pose for {name}")
        yaw, pitch, roll = _paper_angles(p, line, convention, a)  # type: ignore[arg-type]
        rows[name] = PoseRow(name, lat, lon, alt, datum, yaw, pitch, roll)
    if not rows:
        raise InputError(f"{p}: the pose file holds no pose")
    return rows


def check_poses_cover(path: str | Path, photos) -> None:
    """InputError naming the pose file and the photos it has no row for (a batch checks first)."""
    rows = read_poses(path)
    missing = [Path(ph).name for ph in photos if Path(ph).name not in rows]
    if missing:
        more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
        raise InputError(f"{path}: the pose file has no row for {', '.join(missing[:3])}{more}")
