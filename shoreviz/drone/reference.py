"""Reference angles from ground control points (the paper's section 3.2, eq. 21-22).

The paper surveyed two photopoints in each reference photo: Z_OP, the ground point on the
optical axis (the image centre), and Z_e2P, a point on the image-up axis. It measured the
reference yaw psi_r as the azimuth from Z_OP to Z_e2P with a total station, expressed Z_OP
in the nadir frame of psi_r at the camera position (psi = psi_r, theta = phi = 0) and took
theta_r = atan(y / |z|) (eq. 21) and phi_r = -atan(x / |z|) (eq. 22).

Two departures, both exact where the paper is approximate:

* eq. 22 as printed holds only at theta = 0; by default phi_r is the exact inverse of the
  camera rotation (:func:`shoreviz.geo.frames.reference_pitch_roll_deg`; ``literal=True``
  gives the printed form);
* with the axis point, the yaw is solved from both photopoints rather than taken as the
  ground azimuth from Z_OP to Z_e2P: the two differ by about pitch x roll (0.014 deg at
  0.9 deg each).

Reference CSV (``evaluate --reference``): a header with ``photo, yaw_deg, pitch_deg,
roll_deg`` (other columns are kept and ignored); ``photo`` is matched by file name.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geo.frames import LocalFrame, nadir_from_enu, reference_pitch_roll_deg, wrap_deg
from ..io import atomic_write_bytes
from ..sources.metadata import read_metadata
from ..sources.references import CSV_COLUMNS, read_references
from .params import Overrides

Point = tuple[float, float, float]  # latitude (deg), longitude (deg), ellipsoidal height (m)


@dataclass(frozen=True)
class ReferenceAngles:
    """Reference yaw, pitch and roll of a photo from photopoints (eq. 21-22)."""

    photo: str
    yaw_deg: float
    pitch_deg: float
    roll_deg: float
    yaw_from: str  # "given" (--yaw-ref) or "axis point"
    camera: Point
    center_nadir_m: Point  # Z_OP in the nadir frame of the reference yaw (x right, y up, z up)

    def as_dict(self) -> dict:
        """The JSON form."""
        return {"photo": self.photo, "reference": {"yaw_deg": self.yaw_deg, "pitch_deg": self.pitch_deg,
                                                   "roll_deg": self.roll_deg},
                "yaw_from": self.yaw_from,
                "camera": dict(zip(("lat_deg", "lon_deg", "h_m"), self.camera)),
                "center_nadir_m": dict(zip(("x_m", "y_m", "z_m"), self.center_nadir_m))}


def yaw_from_axis_point_deg(center_enu, axis_enu) -> float:
    """Yaw (azimuth of image-up) from the photopoints on the optical and image-up axes.

    Both are local ENU coordinates relative to the camera. The optical axis points at the
    centre point; the axis point lies in the plane of the optical and image-up axes, on the
    image-up side, so image-right = axis x (axis point) and image-up = right x axis.
    """
    e3 = np.asarray(center_enu, float) / np.linalg.norm(center_enu)
    e1 = np.cross(e3, np.asarray(axis_enu, float) / np.linalg.norm(axis_enu))
    n = np.linalg.norm(e1)
    if n < 1e-6:
        raise InputError("the axis point lies on the optical axis (seen from the camera it coincides with the "
                         "centre point): it must be a separate point towards image-up")
    e2 = np.cross(e1 / n, e3)
    return float(wrap_deg(math.degrees(math.atan2(e2[0], e2[1]))))


#: The farthest a photopoint may lie from the camera (m). A photopoint is a surveyed mark seen in
#: the photo: under a drone at 500 m (the highest DJI allows) with the optical axis 85 deg off the
#: nadir, the image centre is 5.7 km away; 50 km is beyond any ground control a total station or
#: GNSS rover measures for one photo, and below a slip of a degree in a coordinate (111 km) or a
#: point of another site (--center-point 0,0,0 was taken, 9000 km off, and gave a roll of -50 deg).
MAX_POINT_DISTANCE_M = 50_000.0
#: --yaw-ref's range (deg), that of correct's --yaw: beyond a full turn it is a slip (720 was taken as 0)
YAW_LIMIT_DEG = Overrides.ANGLE_LIMITS_DEG["yaw"]


def _check_distance(enu, point: Point, flag: str) -> None:
    d = float(np.linalg.norm(enu))
    if not d <= MAX_POINT_DISTANCE_M:
        raise InputError(f"{flag} {','.join(f'{v:g}' for v in point)}: {d / 1000:.1f} km from the camera, farther "
                         f"than a photopoint can be ({MAX_POINT_DISTANCE_M / 1000:g} km); check its coordinates")


def reference_angles(camera: Point, center: Point, yaw_ref_deg: float | None = None, axis: Point | None = None,
                     frame: str = "geodetic", literal: bool = False) -> tuple[float, float, float, Point]:
    """(yaw, pitch, roll, centre point in the nadir frame) from the camera position and photopoints."""
    if (yaw_ref_deg is None) == (axis is None):
        raise InputError("give either --yaw-ref DEG or --axis-point LAT,LON,H (one of the two)")
    if yaw_ref_deg is not None and not (math.isfinite(yaw_ref_deg) and abs(yaw_ref_deg) <= YAW_LIMIT_DEG):
        raise InputError(f"--yaw-ref {yaw_ref_deg:g}: out of range (the yaw is in -{YAW_LIMIT_DEG:g}..{YAW_LIMIT_DEG:g}"
                         f" deg)")
    local = LocalFrame(*camera, frame)
    c = local.enu_from_geodetic(*center)
    _check_distance(c, center, "--center-point")
    if axis is not None:
        _check_distance(local.enu_from_geodetic(*axis), axis, "--axis-point")
    if c[2] >= 0:
        raise InputError(f"the centre point (height {center[2]:.2f} m) is not below the camera "
                         f"({camera[2]:.2f} m): check the heights (both ellipsoidal)")
    yaw = float(wrap_deg(yaw_ref_deg)) if axis is None else yaw_from_axis_point_deg(c, local.enu_from_geodetic(*axis))
    xyz = nadir_from_enu(yaw) @ c
    pitch, roll = reference_pitch_roll_deg(xyz, literal=literal)
    return yaw, pitch, roll, (float(xyz[0]), float(xyz[1]), float(xyz[2]))


def reference_for_photo(photo: str | os.PathLike, center: Point, yaw_ref_deg: float | None = None,
                        axis: Point | None = None, frame: str = "geodetic", literal: bool = False
                        ) -> ReferenceAngles:
    """Reference angles of a photo, its camera position read from its metadata (the paper's way)."""
    meta = read_metadata(photo)
    missing = [name for name, v in (("GpsLatitude", meta.lat_deg), ("GpsLongtitude", meta.lon_deg),
                                    ("AbsoluteAltitude", meta.alt_m)) if v is None]
    if missing:
        raise InputError(f"{photo}: no {', '.join(missing)} in the photo's metadata: the reference angles need "
                         "the camera position")
    camera = (float(meta.lat_deg), float(meta.lon_deg), float(meta.alt_m))  # type: ignore[arg-type]
    yaw, pitch, roll, xyz = reference_angles(camera, center, yaw_ref_deg, axis, frame, literal)
    return ReferenceAngles(str(photo), yaw, pitch, roll, "given" if axis is None else "axis point", camera, xyz)


def parse_point(text: str, flag: str) -> Point:
    """'LAT,LON,H' -> (lat, lon, h); InputError naming the option otherwise."""
    try:
        lat, lon, h = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"{flag} must be LAT,LON,H (degrees, degrees, ellipsoidal metres), not {text!r}") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180 and all(map(math.isfinite, (lat, lon, h)))):
        raise InputError(f"{flag}: position out of range ({text})")
    return lat, lon, h


# --------------------------------------------------------------------------- the reference CSV
def update_reference_csv(path: str | os.PathLike, ref: ReferenceAngles) -> None:
    """Add (or replace) the photo's row in a reference CSV, written atomically."""
    p = Path(path)
    rows, columns = [], list(CSV_COLUMNS)
    if p.exists():
        read_references(p)  # a file this cannot read is not overwritten
        reader = csv.DictReader(io.StringIO(p.read_text(encoding="utf-8-sig")))
        columns += [c for c in (reader.fieldnames or ()) if c not in columns]
        rows = [r for r in reader if Path(r["photo"].strip()).name != Path(ref.photo).name]
    rows.append({"photo": Path(ref.photo).name, "yaw_deg": repr(ref.yaw_deg), "pitch_deg": repr(ref.pitch_deg),
                 "roll_deg": repr(ref.roll_deg)})
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, restval="", lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    atomic_write_bytes(p, buf.getvalue().encode())
