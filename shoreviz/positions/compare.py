"""Projection centres from the drone's GNSS, with the lever arm, against an aerial triangulation.

Seed 3 (Wierzbicki & Krasuski): each photo's projection centre from GNSS (eq. 2: the antenna
position plus the camera offset) is compared with the one from the AT (eq. 3-4), giving
DX, DY, DZ (eq. 5) = GNSS - AT; Table 2 summarises them, Table 3 fits a line to each over the
epoch.

Conventions:

* **Lever arm** ``(F, R, D)`` metres from the GNSS antenna phase centre to the camera's
  projection centre, in the aircraft **body frame** (x forward, y right, z down). It is rotated
  by the aircraft attitude (DJI ``Flight{Yaw,Pitch,Roll}Degree``; aerospace Z-Y-X:
  ``R_ned_from_body = Rz(yaw) Ry(pitch) Rx(roll)``; yaw clockwise from north, pitch > 0 nose
  up, roll > 0 right wing down) into NED, then to ENU (E = N_e, N = N_n, U = -N_d), and added to
  the antenna position: ``C = X_antenna + R e_body`` (the seed's eq. 2 adds ``e`` in the mapping
  frame, which is right only at zero attitude). A 1 m forward arm at yaw 90 moves the centre 1 m
  East.
* **Differences** DX, DY, DZ = GNSS - AT in the output CRS (``crs``; default the UTM zone of the
  photos' mean position, heights ellipsoidal), as the seed's eq. 5.
* **Epoch**: the photo's index (0, 1, ...) in capture order (by capture time when every photo has
  one, else by file name). **Time**: seconds since the first capture.
* **Table 2**: mean, sample std (n - 1), min, max, median. **Table 3**: least-squares line
  ``D = slope * x + intercept``; the fit error is the RMS of the residuals, sqrt(sum r^2 / n).
* **Time offset**: the horizontal (E, N) differences regressed on the flight velocity:
  ``D_i = b + v_i dt`` (b a constant E, N bias). ``dt > 0`` means the GNSS positions are those of
  ``dt`` later than the exposure. The std comes from the residuals (2n - 3 degrees of freedom).
  The velocity is DJI's Flight{X,Y,Z}Speed (X north, Y east, Z down, m/s) when every photo has it,
  else central differences of the AT centres over the capture times.
* **Angles**: the AT rotations in the paper's yaw/pitch/roll (:mod:`shoreviz.geo.frames`), against
  the gimbal angles converted by :func:`shoreviz.geo.frames.paper_from_dji`.
"""

from __future__ import annotations

import csv
import datetime as _dt
import io
import math
import os
import re
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from pyproj import CRS, Transformer

from ..errors import InputError
from ..geo.frames import geodetic_from_ecef, paper_from_dji, wrap_deg
from ..sources.metadata import read_metadata
from ..sources.references import CSV_COLUMNS as REFERENCE_COLUMNS
from .exterior import ExteriorModel, ecef_from_crs, enu_from_ecef, paper_angles, parse_crs, utm_crs

__all__ = [
    "GnssPosition",
    "AxisStats",
    "LineFit",
    "TimeOffset",
    "AngleStats",
    "PhotoComparison",
    "PositionsResult",
    "parse_lever_arm",
    "lever_arm_enu",
    "read_gnss_positions",
    "read_trajectory",
    "table2",
    "table3",
    "estimate_time_offset",
    "compare_positions",
]

AXES = ("dx_m", "dy_m", "dz_m")
WGS84_3D = CRS.from_epsg(4979)


# --------------------------------------------------------------------------- inputs
@dataclass(frozen=True)
class GnssPosition:
    """What a photo (and an optional trajectory file) says about where and when it was taken."""

    photo: str
    path: str
    lat_deg: float
    lon_deg: float
    h_m: float
    source: str  # "xmp" or "exif"
    time_s: float | None = None  # capture time, seconds (POSIX from EXIF, or the trajectory's clock)
    time_source: str | None = None
    rtk_flag: int | None = None
    rtk_std_m: tuple[float, float, float] | None = None  # (lon, lat, height)
    flight_ypr_deg: tuple[float, float, float] | None = None
    gimbal_paper_deg: tuple[float, float, float] | None = None
    velocity_ned_mps: tuple[float, float, float] | None = None


def parse_lever_arm(text: str | None) -> tuple[float, float, float]:
    """'F,R,D' metres -> (F, R, D); InputError naming --lever-arm otherwise."""
    if text is None or not str(text).strip():
        return 0.0, 0.0, 0.0
    try:
        f, r, d = (float(v) for v in str(text).split(","))
    except ValueError:
        raise InputError(f"--lever-arm must be FWD,RIGHT,DOWN in metres (e.g. 0.05,0,0.12), not {text!r}") from None
    if not all(map(math.isfinite, (f, r, d))):
        raise InputError(f"--lever-arm: values must be finite ({text})")
    return f, r, d


def lever_arm_enu(lever_frd_m, flight_yaw_deg: float, flight_pitch_deg: float, flight_roll_deg: float) -> np.ndarray:
    """The body-frame lever arm (F, R, D) rotated into ENU by the aircraft attitude (aerospace Z-Y-X)."""
    psi, th, ph = (math.radians(a) for a in (flight_yaw_deg, flight_pitch_deg, flight_roll_deg))
    cps, sps, cth, sth, cph, sph = math.cos(psi), math.sin(psi), math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
    rz = np.array([[cps, -sps, 0], [sps, cps, 0], [0, 0, 1]])
    ry = np.array([[cth, 0, sth], [0, 1, 0], [-sth, 0, cth]])
    rx = np.array([[1, 0, 0], [0, cph, -sph], [0, sph, cph]])
    ned = rz @ ry @ rx @ np.asarray(lever_frd_m, dtype=float)
    return np.array([ned[1], ned[0], -ned[2]])


def _exif_time_s(stamp: str | None) -> float | None:
    """Seconds (POSIX, the camera clock taken as UTC) from 'YYYY:MM:DD HH:MM:SS[.fff]'."""
    if not stamp:
        return None
    m = re.match(r"^(\d{4}):(\d{2}):(\d{2})[ T](\d{2}):(\d{2}):(\d{2})(\.\d+)?", stamp.strip())
    if not m:
        return None
    y, mo, d, hh, mm, ss = (int(v) for v in m.groups()[:6])
    try:
        t = _dt.datetime(y, mo, d, hh, mm, ss, tzinfo=_dt.UTC).timestamp()
    except ValueError:
        return None
    return t + (float(m.group(7)) if m.group(7) else 0.0)


def read_trajectory(path: str | os.PathLike, names: list[str]) -> dict[str, float]:
    """{photo file name: capture time (s)} from a trajectory file.

    * DJI ``Timestamp.MRK`` (``*.MRK``): per line ``index  seconds-of-week  [week]  ...``; line
      ``index`` belongs to the photo whose file name ends in that number (``DJI_0018.JPG`` = 18).
      Times are GPS seconds (week * 604800 + seconds of week, since 1980-01-06).
    * CSV with a header holding ``photo`` and ``time`` (seconds, or ISO 8601 date-time).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except OSError as e:
        raise InputError(f"{p}: cannot read the trajectory ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise InputError(f"{p}: not a trajectory (not UTF-8 text: byte {e.start})") from None
    out: dict[str, float] = {}
    if p.suffix.lower() == ".mrk":
        by_number: dict[int, str] = {}
        for n in names:
            m = re.search(r"(\d+)\D*$", Path(n).stem)
            if m:
                by_number[int(m.group(1))] = n
        for k, line in enumerate(text.splitlines(), 1):
            parts = line.split()
            if not parts:
                continue
            m = re.match(r"^(\d+)\s+([0-9.]+)\s+\[(\d+)\]", line.strip())
            if not m:
                raise InputError(f"{p}, line {k}: not a Timestamp.MRK line ('index seconds [week] ...')")
            idx, sow, week = int(m.group(1)), float(m.group(2)), int(m.group(3))
            if idx in by_number:
                out[by_number[idx]] = week * 604800.0 + sow
        return out
    reader = csv.DictReader(io.StringIO(text))
    cols = {(c or "").strip().lower(): c for c in (reader.fieldnames or [])}
    if "photo" not in cols or "time" not in cols:
        raise InputError(f"{p}: the trajectory CSV needs the columns photo and time")
    for row in reader:
        name = Path(row[cols["photo"]].strip()).name
        value = row[cols["time"]].strip()
        try:
            t = float(value)
        except ValueError:
            try:
                d = _dt.datetime.fromisoformat(value)
            except ValueError:
                raise InputError(f"{p}, line {reader.line_num}: time must be seconds or ISO 8601, not {value!r}") \
                    from None
            t = (d if d.tzinfo else d.replace(tzinfo=_dt.UTC)).timestamp()
        out[name] = t
    return out


def read_gnss_positions(photos, trajectory: str | os.PathLike | None = None) -> list[GnssPosition]:
    """GNSS antenna positions (and capture times, attitudes) of photos, read from their metadata.

    Position: the DJI XMP GpsLatitude/GpsLongtitude, else EXIF GPS; height: XMP AbsoluteAltitude,
    else EXIF GPSAltitude (both taken as ellipsoidal). Capture time: the trajectory file when
    given, else EXIF DateTimeOriginal. Raises InputError naming the photo when it has no position.
    """
    paths = [Path(p) for p in photos]
    names = [p.name for p in paths]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"photos with the same file name given twice: {', '.join(dup)} (photos are matched by name)")
    times = read_trajectory(trajectory, names) if trajectory is not None else {}
    out = []
    for p in paths:
        m = read_metadata(p)
        if m.lat_deg is None or m.lon_deg is None:
            raise InputError(f"{p}: no GNSS position in the photo (neither DJI XMP GpsLatitude/GpsLongtitude nor "
                             "EXIF GPS)")
        h = m.alt_m if m.alt_m is not None else m.exif_gps_alt_m
        if h is None:
            raise InputError(f"{p}: no height in the photo (neither XMP AbsoluteAltitude nor EXIF GPSAltitude)")
        src = "xmp" if "GpsLatitude" in m.tags else "exif"
        if trajectory is not None:
            t, ts = times.get(p.name), ("trajectory" if p.name in times else None)
        else:
            t = _exif_time_s(m.datetime_original)
            ts = "exif" if t is not None else None
        fl = ((m.flight_yaw_deg, m.flight_pitch_deg, m.flight_roll_deg)
              if None not in (m.flight_yaw_deg, m.flight_pitch_deg, m.flight_roll_deg) else None)
        gimbal = None
        if None not in (m.gimbal_yaw_deg, m.gimbal_pitch_deg, m.gimbal_roll_deg):
            y, pi, r, _ = paper_from_dji(m.gimbal_yaw_deg, m.gimbal_pitch_deg, m.gimbal_roll_deg)  # type: ignore[arg-type]
            gimbal = (y, pi, r)
        vel = None
        speeds = [m.tags.get(k) for k in ("FlightXSpeed", "FlightYSpeed", "FlightZSpeed")]
        if all(speeds):
            try:
                vel = tuple(float(s) for s in speeds)  # type: ignore[arg-type]
            except ValueError:
                vel = None
        std = ((m.rtk_std_lon_m, m.rtk_std_lat_m, m.rtk_std_hgt_m)
               if None not in (m.rtk_std_lon_m, m.rtk_std_lat_m, m.rtk_std_hgt_m) else None)
        out.append(GnssPosition(p.name, str(p), float(m.lat_deg), float(m.lon_deg), float(h), src, t, ts, m.rtk_flag,
                                std, fl, gimbal, vel))  # type: ignore[arg-type]
    return out


# --------------------------------------------------------------------------- statistics
@dataclass(frozen=True)
class AxisStats:
    """One column of Table 2."""

    axis: str
    n: int
    mean_m: float
    std_m: float
    min_m: float
    max_m: float
    median_m: float


@dataclass(frozen=True)
class LineFit:
    """One column of Table 3: D = slope * x + intercept."""

    axis: str
    against: str  # "epoch" or "time"
    n: int
    slope_m_per_unit: float
    intercept_m: float
    fit_rms_m: float


@dataclass(frozen=True)
class TimeOffset:
    """Camera-GNSS time offset from regressing the horizontal differences on the velocity."""

    offset_ms: float
    std_ms: float
    n: int
    bias_east_m: float
    bias_north_m: float
    residual_rms_m: float
    velocity_source: str


@dataclass(frozen=True)
class AngleStats:
    """Gimbal (metadata) angle minus AT angle, over the photos with both."""

    angle: str
    n: int
    mean_deg: float
    std_deg: float
    min_deg: float
    max_deg: float


def table2(d) -> tuple[AxisStats, ...]:
    """Table 2 of the seed: mean, std (n - 1), min, max and median of each column of d (n, 3)."""
    d = np.asarray(d, dtype=float).reshape(-1, 3)
    n = len(d)
    out = []
    for k, axis in enumerate(AXES):
        col = d[:, k]
        out.append(AxisStats(axis, n, float(np.mean(col)), float(np.std(col, ddof=1)) if n > 1 else math.nan,
                             float(np.min(col)), float(np.max(col)), float(np.median(col))))
    return tuple(out)


def table3(x, d, against: str) -> tuple[LineFit, ...]:
    """Table 3 of the seed: the least-squares line of each column of d (n, 3) against x."""
    x = np.asarray(x, dtype=float).reshape(-1)
    d = np.asarray(d, dtype=float).reshape(-1, 3)
    a = np.column_stack([x, np.ones_like(x)])
    out = []
    for k, axis in enumerate(AXES):
        (slope, intercept), *_ = np.linalg.lstsq(a, d[:, k], rcond=None)
        r = d[:, k] - (slope * x + intercept)
        out.append(LineFit(axis, against, len(x), float(slope), float(intercept), float(np.sqrt(np.mean(r * r)))))
    return tuple(out)


def estimate_time_offset(d_en, v_en, velocity_source: str = "") -> TimeOffset | None:
    """Least squares ``D_i = b + v_i dt`` on horizontal differences d_en (n, 2) and velocities v_en (n, 2).

    Returns None when there are fewer than 3 photos or the velocity does not vary enough to
    separate dt from the bias.
    """
    d = np.asarray(d_en, dtype=float).reshape(-1, 2)
    v = np.asarray(v_en, dtype=float).reshape(-1, 2)
    ok = np.all(np.isfinite(d), axis=1) & np.all(np.isfinite(v), axis=1)
    d, v = d[ok], v[ok]
    n = len(d)
    if n < 3:
        return None
    a = np.zeros((2 * n, 3))
    a[0::2, 0] = 1.0
    a[1::2, 1] = 1.0
    a[0::2, 2] = v[:, 0]
    a[1::2, 2] = v[:, 1]
    y = d.reshape(-1)
    ata = a.T @ a
    if np.linalg.cond(ata) > 1e12:
        return None
    sol = np.linalg.solve(ata, a.T @ y)
    r = y - a @ sol
    dof = 2 * n - 3
    s2 = float(r @ r) / dof if dof > 0 else math.nan
    cov = s2 * np.linalg.inv(ata)
    return TimeOffset(float(sol[2] * 1000.0), float(math.sqrt(cov[2, 2]) * 1000.0), n, float(sol[0]), float(sol[1]),
                      float(np.sqrt(np.mean(r * r))), velocity_source)


# --------------------------------------------------------------------------- the comparison
@dataclass(frozen=True)
class PhotoComparison:
    """One row of ``positions.csv``."""

    photo: str
    epoch: int
    time_s: float | None
    gnss_xyz: tuple[float, float, float]  # projection centre from GNSS (+ lever arm), output CRS
    at_xyz: tuple[float, float, float]  # projection centre from the AT, output CRS
    d_m: tuple[float, float, float]  # GNSS - AT in the output CRS
    d_enu_m: tuple[float, float, float]  # GNSS - AT in the local ENU frame
    gnss_lat_lon_h: tuple[float, float, float]  # the camera centre from GNSS
    at_lat_lon_h: tuple[float, float, float]
    lever_enu_m: tuple[float, float, float]
    velocity_enu_mps: tuple[float, float, float] | None
    rtk_flag: int | None
    gimbal_deg: tuple[float, float, float] | None  # paper convention
    at_deg: tuple[float, float, float] | None  # paper convention, from the AT rotation
    rtk_std_m: tuple[float, float, float] | None = None  # DJI RtkStd{Lon,Lat,Hgt}


@dataclass(frozen=True)
class PositionsResult:
    """Everything ``shoreviz positions`` reports."""

    crs: str
    crs_name: str
    model: str
    model_format: str
    lever_arm_frd_m: tuple[float, float, float]
    photos: tuple[PhotoComparison, ...]
    table2: tuple[AxisStats, ...]
    table3_epoch: tuple[LineFit, ...]
    table3_time: tuple[LineFit, ...] | None
    time_offset: TimeOffset | None
    angles: tuple[AngleStats, ...]
    only_in_photos: tuple[str, ...]  # photos given but not in the model
    only_in_model: tuple[str, ...]  # model images not among the photos
    warnings: tuple[str, ...] = ()
    angles_excluded: tuple[str, ...] = ()  # photos whose AT yaw is > 90 deg from the gimbal yaw

    def as_dict(self) -> dict:
        """JSON-ready dict (NaN -> None)."""
        def clean(v):
            if isinstance(v, float):
                return v if math.isfinite(v) else None
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, (list, tuple)):
                return [clean(x) for x in v]
            return v
        return clean({
            "crs": self.crs, "crs_name": self.crs_name, "model": self.model, "model_format": self.model_format,
            "lever_arm_frd_m": list(self.lever_arm_frd_m), "n_photos": len(self.photos),
            "table2": [asdict(s) for s in self.table2],
            "table3": {"epoch": [asdict(f) for f in self.table3_epoch],
                       "time": None if self.table3_time is None else [asdict(f) for f in self.table3_time]},
            "time_offset": None if self.time_offset is None else asdict(self.time_offset),
            "angles": [asdict(a) for a in self.angles],
            "only_in_photos": list(self.only_in_photos), "only_in_model": list(self.only_in_model),
            "warnings": list(self.warnings), "angles_excluded": list(self.angles_excluded),
            "photos": [asdict(p) for p in self.photos],
        })

    def positions_csv(self) -> str:
        """``positions.csv``: photo, epoch, time, GNSS and AT centres in the CRS, differences, angles."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["photo", "epoch", "time_s", "gnss_x", "gnss_y", "gnss_z", "at_x", "at_y", "at_z", "dx_m", "dy_m",
                    "dz_m", "de_m", "dn_m", "du_m", "gnss_lat_deg", "gnss_lon_deg", "gnss_h_m", "at_lat_deg",
                    "at_lon_deg", "at_h_m", "rtk_flag", "gimbal_yaw_deg", "gimbal_pitch_deg", "gimbal_roll_deg",
                    "at_yaw_deg", "at_pitch_deg", "at_roll_deg", "rtk_std_lon_m", "rtk_std_lat_m", "rtk_std_hgt_m"])
        for p in self.photos:
            def f(v, fmt="{:.4f}"):
                return "" if v is None else fmt.format(v)
            row = [p.photo, p.epoch, f(p.time_s, "{:.3f}")]
            row += [f"{v:.4f}" for v in (*p.gnss_xyz, *p.at_xyz, *p.d_m, *p.d_enu_m)]
            row += [f"{p.gnss_lat_lon_h[0]:.9f}", f"{p.gnss_lat_lon_h[1]:.9f}", f"{p.gnss_lat_lon_h[2]:.4f}",
                    f"{p.at_lat_lon_h[0]:.9f}", f"{p.at_lat_lon_h[1]:.9f}", f"{p.at_lat_lon_h[2]:.4f}",
                    "" if p.rtk_flag is None else p.rtk_flag]
            row += [f(v, "{:.5f}") for v in (p.gimbal_deg or (None,) * 3)]
            row += [f(v, "{:.5f}") for v in (p.at_deg or (None,) * 3)]
            row += [f(v, "{:.4f}") for v in (p.rtk_std_m or (None,) * 3)]
            w.writerow(row)
        return buf.getvalue()

    def table2_csv(self) -> str:
        """Table 2 as CSV (one row per axis)."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["axis", "n", "mean_m", "std_m", "min_m", "max_m", "median_m"])
        for s in self.table2:
            w.writerow([s.axis, s.n, *(repr(v) for v in (s.mean_m, s.std_m, s.min_m, s.max_m, s.median_m))])
        return buf.getvalue()

    def table3_csv(self) -> str:
        """Table 3 as CSV (one row per axis and regressor)."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["axis", "against", "n", "slope", "intercept_m", "fit_rms_m"])
        for f in (*self.table3_epoch, *(self.table3_time or ())):
            w.writerow([f.axis, f.against, f.n, repr(f.slope_m_per_unit), repr(f.intercept_m), repr(f.fit_rms_m)])
        return buf.getvalue()

    def reference_csv(self) -> str:
        """The AT angles as a reference CSV (``photo, yaw_deg, pitch_deg, roll_deg``) for ``evaluate``.

        The photos of ``angles_excluded`` (the AT's yaw more than 90 deg from the gimbal's: pixels rotated by
        180 deg, which the angle statistics leave out) are left out here too: their AT angles are not the
        camera's, and evaluate would count a half turn as the correction's error."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(list(REFERENCE_COLUMNS))
        excluded = set(self.angles_excluded)
        for p in self.photos:
            if p.at_deg is not None and p.photo not in excluded:
                w.writerow([p.photo, *(repr(v) for v in p.at_deg)])
        return buf.getvalue()


def _velocities_from_centres(t: np.ndarray, c_enu: np.ndarray, max_gap_s: float | None,
                             max_turn_deg: float = 30.0) -> np.ndarray:
    """Central-difference velocities (n, 3) of the centres c_enu over the times t.

    A neighbour further than ``max_gap_s`` (default 1.5 x the median interval) is not used;
    one-sided differences at the ends of runs; where the two one-sided velocities turn by more
    than ``max_turn_deg`` (a turn between strips) the velocity is undefined (NaN).
    """
    n = len(t)
    v = np.full((n, 3), np.nan)
    if n < 2:
        return v
    gap = max_gap_s if max_gap_s is not None else 1.5 * float(np.median(np.diff(t)))
    for i in range(n):
        back = (c_enu[i] - c_enu[i - 1]) / (t[i] - t[i - 1]) if i > 0 and 0 < t[i] - t[i - 1] <= gap else None
        fwd = (c_enu[i + 1] - c_enu[i]) / (t[i + 1] - t[i]) if i + 1 < n and 0 < t[i + 1] - t[i] <= gap else None
        if back is not None and fwd is not None:
            nb, nf = np.linalg.norm(back[:2]), np.linalg.norm(fwd[:2])
            cosang = float(back[:2] @ fwd[:2] / (nb * nf)) if nb > 0 and nf > 0 else 1.0
            if cosang < math.cos(math.radians(max_turn_deg)):
                continue
            v[i] = (c_enu[i + 1] - c_enu[i - 1]) / (t[i + 1] - t[i - 1])
        elif back is not None or fwd is not None:
            v[i] = back if back is not None else fwd
    return v


def _t3(v) -> tuple[float, float, float]:
    return float(v[0]), float(v[1]), float(v[2])


def _angle_stats(pairs: list[tuple[tuple[float, float, float], tuple[float, float, float]]]) -> tuple[AngleStats, ...]:
    if not pairs:
        return ()
    g = np.array([p[0] for p in pairs])
    a = np.array([p[1] for p in pairs])
    d = g - a
    d[:, 0] = wrap_deg(d[:, 0])
    out = []
    for k, name in enumerate(("yaw_deg", "pitch_deg", "roll_deg")):
        col = d[:, k]
        out.append(AngleStats(name, len(col), float(np.mean(col)),
                              float(np.std(col, ddof=1)) if len(col) > 1 else math.nan,
                              float(np.min(col)), float(np.max(col))))
    return tuple(out)


def _match_photos(positions: list[GnssPosition], at: dict, source: str,
                  require_all: bool) -> tuple[list[GnssPosition], tuple[str, ...], tuple[str, ...]]:
    """(photos in both, photos only, model images only), matched by file name; InputError when
    none match (with a hint when the names differ in case or extension), when ``require_all``
    and a photo is missing, or when fewer than 2 match."""
    only_photos = tuple(sorted(g.photo for g in positions if g.photo not in at))
    given = {g.photo for g in positions}
    only_model = tuple(sorted(n for n in at if n not in given))
    common = [g for g in positions if g.photo in at]
    if not common:
        hint = ""
        lower = {n.lower(): n for n in at}
        stems = {Path(n).stem.lower(): n for n in at}
        g0 = positions[0].photo
        if g0.lower() in lower or Path(g0).stem.lower() in stems:
            other = lower.get(g0.lower()) or stems[Path(g0).stem.lower()]
            hint = f" (names differ only in case or extension, e.g. {g0!r} and {other!r})"
        raise InputError(f"{source}: none of the {len(positions)} photos is in the AT model (mismatched names"
                         f"{hint}; the model holds e.g. {', '.join(sorted(at)[:3])})")
    if require_all and only_photos:
        raise InputError(f"{source}: {len(only_photos)} photo(s) missing from the AT model: "
                         f"{', '.join(only_photos[:10])}{' ...' if len(only_photos) > 10 else ''}")
    if len(common) < 2:
        raise InputError(f"{source}: only {len(common)} photo in both the model and the photos; need at least 2")
    return common, only_photos, only_model


def _camera_centres(common: list[GnssPosition], lever: tuple[float, ...]) -> tuple[np.ndarray, list[np.ndarray]]:
    """ECEF (n, 3) of the GNSS antenna positions moved by the lever arm (FRD, in the aircraft's
    attitude), and each photo's lever arm in ENU."""
    gnss_ecef = []
    lever_enu = []
    for g in common:
        ant = ecef_from_crs(WGS84_3D, [[g.lon_deg, g.lat_deg, g.h_m]])[0]
        e = lever_arm_enu(lever, *g.flight_ypr_deg) if any(lever) and g.flight_ypr_deg else np.zeros(3)
        lever_enu.append(e)
        gnss_ecef.append(ant + enu_from_ecef(g.lat_deg, g.lon_deg).T @ e)
    return np.array(gnss_ecef), lever_enu


def _in_crs(out_crs: CRS, gnss_ecef: np.ndarray, at_ecef: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both sets of centres in the output CRS (3-D); InputError for a geographic CRS or outside its area."""
    if out_crs.is_geographic:
        raise InputError(f"--crs {out_crs.to_string()} is geographic (degrees): DX, DY, DZ need a projected or "
                         "geocentric CRS in metres (e.g. the UTM zone, or EPSG:2178 as in the seed)")
    out3 = out_crs if out_crs.is_geocentric or len(out_crs.axis_info) >= 3 else out_crs.to_3d()
    to_out = Transformer.from_crs(ECEF_CRS, out3, always_xy=True)
    gx = np.column_stack(to_out.transform(gnss_ecef[:, 0], gnss_ecef[:, 1], gnss_ecef[:, 2]))
    ax = np.column_stack(to_out.transform(at_ecef[:, 0], at_ecef[:, 1], at_ecef[:, 2]))
    if not (np.all(np.isfinite(gx)) and np.all(np.isfinite(ax))):
        raise InputError(f"--crs {out_crs.to_string()}: the photos lie outside its area of use")
    return gx, ax


def _velocities(common: list[GnssPosition], times: np.ndarray | None, at_ecef: np.ndarray,
                centre_deg: tuple[float, float], max_gap_s: float | None) -> tuple[np.ndarray | None, str]:
    """ENU velocities (n, 3) and where they come from: DJI's Flight{X,Y,Z}Speed, else the AT centres
    over the capture times, else none."""
    if all(g.velocity_ned_mps is not None for g in common):
        vel = np.array([[g.velocity_ned_mps[1], g.velocity_ned_mps[0], -g.velocity_ned_mps[2]]  # type: ignore[index]
                        for g in common])
        return vel, "DJI Flight{X,Y,Z}Speed"
    if times is not None:
        c_enu = (at_ecef - at_ecef.mean(axis=0)) @ enu_from_ecef(*centre_deg).T
        return _velocities_from_centres(times, c_enu, max_gap_s), "AT centres over the capture times"
    return None, ""


def _row_warnings(rows: list[PhotoComparison], flipped: list[str], only_photos: tuple[str, ...],
                  only_model: tuple[str, ...]) -> list[str]:
    """Warnings about the compared photos: flipped yaws, RTK without a fixed solution, unmatched names."""
    warnings = []
    if flipped:
        warnings.append(f"AT yaw differs from the gimbal yaw by more than 90 deg for {', '.join(flipped)}: the "
                        "image was probably rotated after capture (or the gimbal yaw is wrong); these photos are "
                        "left out of the angle statistics")
    no_fix = [r.photo for r in rows if r.rtk_flag is not None and r.rtk_flag != 50]
    if no_fix:
        warnings.append(f"RtkFlag is not 50 (fixed) for {len(no_fix)} photo(s): {', '.join(no_fix)}")
    if only_photos:
        warnings.append(f"{len(only_photos)} photo(s) not in the AT model: {', '.join(only_photos)}")
    if only_model:
        warnings.append(f"{len(only_model)} AT image(s) not among the photos: {', '.join(only_model)}")
    return warnings


def compare_positions(photos, model: ExteriorModel, crs: str | CRS | None = None,
                      lever_arm_frd_m=(0.0, 0.0, 0.0), trajectory: str | os.PathLike | None = None,
                      require_all: bool = False, max_gap_s: float | None = None,
                      gnss: list[GnssPosition] | None = None) -> PositionsResult:
    """GNSS projection centres (with the lever arm) against the AT model's: per photo and Tables 2 and 3.

    Photos are matched to the model's images by file name. Photos present in only one source
    are listed in ``only_in_photos`` / ``only_in_model``; ``require_all`` turns a photo missing
    from the model into an InputError. Fewer than 2 common photos is an InputError.
    ``gnss`` may be given instead of reading the photos (tests, other front ends).
    """
    positions = gnss if gnss is not None else read_gnss_positions(photos, trajectory)
    if not positions:
        raise InputError("no photos given")
    at = model.by_name()
    common, only_photos, only_model = _match_photos(positions, at, model.source, require_all)
    lever = tuple(float(v) for v in lever_arm_frd_m)
    if any(lever) and any(g.flight_ypr_deg is None for g in common):
        bad = next(g.photo for g in common if g.flight_ypr_deg is None)
        raise InputError(f"{bad}: --lever-arm needs the aircraft attitude (DJI Flight{{Yaw,Pitch,Roll}}Degree), "
                         "which this photo does not have")

    have_time = all(g.time_s is not None for g in common)
    common.sort(key=(lambda g: (g.time_s, g.photo)) if have_time else (lambda g: g.photo))  # type: ignore[arg-type,return-value]

    gnss_ecef_a, lever_enu = _camera_centres(common, lever)
    at_ecef = np.array([at[g.photo].ecef_m for g in common])

    lat_g, lon_g, h_g = (np.ravel(a) for a in geodetic_from_ecef(gnss_ecef_a))
    lat_a, lon_a, h_a = (np.ravel(a) for a in geodetic_from_ecef(at_ecef))
    out_crs = utm_crs(float(np.mean(lat_g)), float(np.mean(lon_g))) if crs is None else parse_crs(crs, "--crs")
    gx, ax = _in_crs(out_crs, gnss_ecef_a, at_ecef)
    d = gx - ax
    d_enu = np.array([enu_from_ecef(la, lo) @ (ge - ae)
                      for la, lo, ge, ae in zip(lat_g, lon_g, gnss_ecef_a, at_ecef, strict=True)])

    warnings: list[str] = []
    times = np.array([g.time_s for g in common], dtype=float) if have_time else None
    if not have_time:
        warnings.append("not every photo has a capture time: Table 3 against time and the time offset are left out")
    vel, vel_source = _velocities(common, times, at_ecef, (float(np.mean(lat_a)), float(np.mean(lon_a))), max_gap_s)
    toff = estimate_time_offset(d_enu[:, :2], vel[:, :2], vel_source) if vel is not None else None
    if vel is not None and toff is None:
        warnings.append("the velocity does not vary enough (or too few photos) to estimate a time offset")

    rows = []
    pairs = []
    for i, g in enumerate(common):
        o = at[g.photo]
        rot = o.rotation()
        at_deg = paper_angles(rot, o.ecef_m) if rot is not None else None
        if at_deg is not None and g.gimbal_paper_deg is not None:
            pairs.append((g.gimbal_paper_deg, at_deg))
        v = None if vel is None or not np.all(np.isfinite(vel[i])) else tuple(float(x) for x in vel[i])
        rows.append(PhotoComparison(
            g.photo, i, None if times is None else float(times[i] - times[0]), _t3(gx[i]), _t3(ax[i]), _t3(d[i]),
            _t3(d_enu[i]), (float(lat_g[i]), float(lon_g[i]), float(h_g[i])),
            (float(lat_a[i]), float(lon_a[i]), float(h_a[i])), _t3(lever_enu[i]),
            None if v is None else _t3(v), g.rtk_flag, g.gimbal_paper_deg, at_deg, g.rtk_std_m))
    flipped = [r.photo for r in rows if r.gimbal_deg is not None and r.at_deg is not None
               and abs(float(wrap_deg(r.gimbal_deg[0] - r.at_deg[0]))) > 90.0]
    if flipped:
        pairs = [(r.gimbal_deg, r.at_deg) for r in rows if r.gimbal_deg is not None and r.at_deg is not None
                 and r.photo not in flipped]
    warnings += _row_warnings(rows, flipped, only_photos, only_model)
    epochs = np.arange(len(rows), dtype=float)
    t3_time = table3(np.array([r.time_s for r in rows]), d, "time") if times is not None else None
    return PositionsResult(
        out_crs.to_string(), out_crs.name, model.source, model.format, lever, tuple(rows), table2(d),  # type: ignore[arg-type]
        table3(epochs, d, "epoch"), t3_time, toff, _angle_stats(pairs), only_photos, only_model, tuple(warnings),
        tuple(flipped))


ECEF_CRS = CRS.from_epsg(4978)
