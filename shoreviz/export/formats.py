"""Per-photo records written as orthority, ODM and Metashape/Pix4D files (the formats written here, no library).

Input: plain :class:`PhotoRecord` objects (projection centre in WGS84, the paper's yaw/pitch/roll
in the local level frame, the camera). Output, in the CRS asked (:mod:`shoreviz.export.grid`):

* ``orthority``: ``int_param.yaml`` (orthority's interior parameter file: ``type`` brown or
  pinhole, ``im_size``, ``focal_len`` and ``sensor_size`` in pixels, ``cx``, ``cy`` in OpenSfM's
  normalised image coordinates, ``k1 k2 p1 p2 k3``) and ``ext_param.geojson`` (a FeatureCollection
  with ``world_crs``; per photo ``filename``, ``camera``, ``xyz``, ``opk`` in radians);
* ``odm``: ``geo.txt`` (first line the CRS; then ``image x y z yaw pitch roll [horizontal
  accuracy vertical accuracy]``, the angles DJI's gimbal angles);
* ``csv``: ``exterior.csv`` (filename, x, y, z, omega, phi, kappa in degrees, the paper's and DJI's
  angles, the std of each angle) and ``exterior.prj`` (the CRS as WKT), which Metashape's Import
  Reference and orthority's CSV reader both read;
* always ``export.json``: what was exported and what was not (with its status), the CRS, the
  height datum, and per photo the grid's convergence and scale.

Angles: ``opk`` is the photogrammetric (PATB) convention orthority uses: the camera axes x right,
y up, z backwards; ``R = Rx(omega) Ry(phi) Rz(kappa)`` rotates camera into world (grid) axes. It is
computed per photo from the exact ENU -> grid rotation at that camera.

Heights for orthority: orthority treats the grid as Cartesian, but a projected CRS scales horizontal
distances by k and heights by 1. With ``scale_heights`` (the default when the water plane's height
is known) the camera's height above the plane is multiplied by k, so that orthority's camera puts
the plane's points exactly where the true camera does (without it, up to ~1 px at a 20 MP photo's
corner in a UTM zone). ODM and the CSV always carry the true heights.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from ..cameras.frame import FrameCamera
from ..errors import InputError
from ..geo.frames import camera_from_enu, dji_from_paper
from ..io import LOCK_NAME, atomic_write_text, remove_orphans, run_lock
from .grid import GridCRS, grid_frames

FORMATS = ("orthority", "odm", "csv")
FILES = {"orthority": ("int_param.yaml", "ext_param.geojson"), "odm": ("geo.txt",),
         "csv": ("exterior.csv", "exterior.prj")}
LISTING = "export.json"
#: the PATB camera rows (right, up, backwards) from the paper's rows (right, up, optical axis)
PATB_FROM_PAPER = np.diag([1.0, 1.0, -1.0])


@dataclass(frozen=True)
class PhotoRecord:
    """One photo to export: where the projection centre is and how the camera looks."""

    photo: str  # the image's file name, as the mapping tool will see it
    status: str  # "ok", ... ; positions: "at" / "gnss"
    lat_deg: float | None
    lon_deg: float | None
    h_m: float | None  # WGS84 ellipsoidal height of the projection centre
    angles_deg: tuple[float, float, float] | None = None  # paper yaw, pitch, roll (ENU)
    std_deg: tuple[float | None, float | None, float | None] | None = None
    camera: FrameCamera | None = None
    plane_height_m: float | None = None  # WGS84 ellipsoidal height of the ground / water plane
    accuracy_m: tuple[float, float] | None = None  # horizontal, vertical position std
    source: str = ""  # the file it came from
    note: str = ""  # why it cannot be exported, when it cannot


@dataclass(frozen=True)
class GridPose:
    """A record in the grid: coordinates, omega/phi/kappa, and the grid's convergence and scale there."""

    record: PhotoRecord
    xyz: tuple[float, float, float]  # true coordinates in the CRS
    z_orthority: float  # z written for orthority (the height above the plane scaled by k)
    opk_rad: tuple[float, float, float] | None
    opk_std_deg: tuple[float | None, float | None, float | None] | None
    convergence_deg: float
    scale: float

    @property
    def world_from_camera(self) -> np.ndarray | None:
        """orthority's rotation: PATB camera axes -> grid axes."""
        return None if self.opk_rad is None else rotation_from_opk(*self.opk_rad)


@dataclass(frozen=True)
class ExportReport:
    """What an export wrote and left out."""

    out_dir: str
    fmt: str
    crs: str
    height_datum: str
    files: tuple[str, ...]
    exported: tuple[GridPose, ...]
    skipped: tuple[PhotoRecord, ...]  # with their status / note
    statuses: tuple[str, ...]
    warnings: tuple[str, ...] = field(default=())

    def as_dict(self) -> dict:
        """The listing (``export.json``)."""
        def num(v, nd=6):
            return None if v is None or not math.isfinite(v) else round(float(v), nd)
        return {
            "format": self.fmt, "crs": self.crs, "height_datum": self.height_datum, "statuses": list(self.statuses),
            "files": list(self.files), "n_exported": len(self.exported), "n_skipped": len(self.skipped),
            "exported": [{"photo": p.record.photo, "status": p.record.status, "source": p.record.source,
                          "x": p.xyz[0], "y": p.xyz[1], "z": p.xyz[2], "z_orthority": p.z_orthority,
                          "opk_deg": None if p.opk_rad is None else [math.degrees(a) for a in p.opk_rad],
                          "convergence_deg": num(p.convergence_deg, 9), "grid_scale": num(p.scale, 12)}
                         for p in self.exported],
            "skipped": [{"photo": r.photo, "status": r.status, "source": r.source, "why": r.note or
                         f"status {r.status} not among --statuses {','.join(self.statuses)}"} for r in self.skipped],
            "warnings": list(self.warnings), "version": __version__,
        }


# --------------------------------------------------------------------------- rotations
def rotation_from_opk(omega_rad: float, phi_rad: float, kappa_rad: float) -> np.ndarray:
    """``Rx(omega) Ry(phi) Rz(kappa)``: PATB camera axes -> world axes (orthority's and Pix4D's)."""
    co, so = math.cos(omega_rad), math.sin(omega_rad)
    cp, sp = math.cos(phi_rad), math.sin(phi_rad)
    ck, sk = math.cos(kappa_rad), math.sin(kappa_rad)
    rx = np.array([[1, 0, 0], [0, co, -so], [0, so, co]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[ck, -sk, 0], [sk, ck, 0], [0, 0, 1]])
    return rx @ ry @ rz


def opk_from_rotation(r: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`rotation_from_opk` (radians; phi in [-pi/2, pi/2])."""
    r = np.asarray(r, dtype=float)
    omega = math.atan2(-r[1, 2], r[2, 2])
    phi = math.asin(max(-1.0, min(1.0, r[0, 2])))
    kappa = math.atan2(-r[0, 1], r[0, 0])
    return omega, phi, kappa


def world_from_patb(angles_deg, grid_from_enu: np.ndarray) -> np.ndarray:
    """PATB camera axes -> grid axes of paper angles (yaw, pitch, roll) at a camera."""
    rows = PATB_FROM_PAPER @ camera_from_enu(*angles_deg)  # PATB axes in ENU, as rows
    return np.asarray(grid_from_enu, dtype=float) @ rows.T


def _opk_std_deg(angles_deg, std_deg, grid_from_enu) -> tuple[float | None, float | None, float | None] | None:
    """First-order std of omega, phi, kappa from independent yaw/pitch/roll std."""
    if std_deg is None or any(s is None or not math.isfinite(s) for s in std_deg):
        return None
    base = np.array(opk_from_rotation(world_from_patb(angles_deg, grid_from_enu)))
    jac = np.empty((3, 3))
    h = 1e-4
    for j in range(3):
        a = list(angles_deg)
        a[j] += h
        d = np.array(opk_from_rotation(world_from_patb(a, grid_from_enu))) - base
        d = (d + math.pi) % (2 * math.pi) - math.pi
        jac[:, j] = np.degrees(d) / h
    sd = np.sqrt((jac**2) @ np.square(np.asarray(std_deg, dtype=float)))
    return float(sd[0]), float(sd[1]), float(sd[2])


def grid_poses(records: Sequence[PhotoRecord], grid: GridCRS, scale_heights: bool = True) -> list[GridPose]:
    """Each record in the grid: coordinates, omega/phi/kappa from the exact rotation at its camera."""
    if not records:
        return []
    lat = np.array([r.lat_deg for r in records], dtype=float)
    lon = np.array([r.lon_deg for r in records], dtype=float)
    h = np.array([r.h_m for r in records], dtype=float)
    gf = grid_frames(grid, lat, lon, h)
    out = []
    for i, r in enumerate(records):
        opk = std = None
        if r.angles_deg is not None:
            opk = opk_from_rotation(world_from_patb(r.angles_deg, gf.grid_from_enu[i]))
            std = _opk_std_deg(r.angles_deg, r.std_deg, gf.grid_from_enu[i])
        z = float(gf.xyz[i, 2])
        k = float(gf.scale[i])
        z_oty = z
        if scale_heights and r.plane_height_m is not None:
            z_oty = z - (1.0 - k) * (float(h[i]) - r.plane_height_m)
        out.append(GridPose(r, (float(gf.xyz[i, 0]), float(gf.xyz[i, 1]), z), z_oty, opk, std,
                            float(gf.convergence_deg[i]), k))
    return out


# --------------------------------------------------------------------------- writers
def camera_id(camera: FrameCamera) -> str:
    """A stable name for a camera's interior parameters (one YAML entry per distinct camera)."""
    return f"shoreviz_{camera.width_px}x{camera.height_px}_f{camera.fx_px:.2f}"


def orthority_interior(camera: FrameCamera) -> dict:
    """orthority's interior parameters of a camera (exact: pixel focal lengths, its (W-1)/2 centre).

    orthority puts the principal point at ``(W - 1)/2 + max(W, H) cx``; shoreviz at
    ``W/2 + cx_px`` (NOTES section 2), so ``cx = (cx_px + 1/2) / max(W, H)``. ``sensor_size`` is
    the image size, so ``focal_len`` is in pixels (orthority scales it by im_size / sensor_size).
    """
    w, h = camera.width_px, camera.height_px
    m = float(max(w, h))
    distorted = camera.has_distortion and not camera.image_is_undistorted
    out: dict = {"type": "brown" if distorted else "pinhole", "im_size": [w, h],
                 "focal_len": [float(camera.fx_px), float(camera.fy_px)], "sensor_size": [float(w), float(h)],
                 "cx": (camera.cx_px + 0.5) / m, "cy": (camera.cy_px + 0.5) / m}
    if distorted:
        out.update(k1=float(camera.k1), k2=float(camera.k2), p1=float(camera.p1), p2=float(camera.p2),
                   k3=float(camera.k3))
    return out


def _yaml_value(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_yaml_value(x) for x in v) + "]"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def interior_yaml(cameras: dict[str, FrameCamera]) -> str:
    """``int_param.yaml``: one block per camera id."""
    lines = [f"# interior parameters for orthority (written by shoreviz {__version__})"]
    for cid, cam in cameras.items():
        lines.append(f"{cid}:")
        lines += [f"  {k}: {_yaml_value(v)}" for k, v in orthority_interior(cam).items()]
    return "\n".join(lines) + "\n"


def exterior_geojson(poses: Sequence[GridPose], grid: GridCRS, ids: dict[FrameCamera, str]) -> str:
    """``ext_param.geojson``: orthority's exterior parameter file (``ids``: each camera's YAML key)."""
    feats = []
    for p in poses:
        r = p.record
        assert p.opk_rad is not None and r.camera is not None
        feats.append({"type": "Feature",
                      "properties": {"filename": r.photo, "camera": ids[r.camera],
                                     "xyz": [p.xyz[0], p.xyz[1], p.z_orthority], "opk": list(p.opk_rad)},
                      "geometry": {"type": "Point", "coordinates": [r.lon_deg, r.lat_deg, r.h_m]}})
    return json.dumps({"type": "FeatureCollection", "world_crs": grid.crs.to_wkt(), "features": feats},
                      indent=2, allow_nan=False) + "\n"


def _fmt_xy(grid: GridCRS, v: float) -> str:
    return f"{v:.9f}" if grid.horizontal.is_geographic else f"{v:.4f}"


def geo_txt(poses: Sequence[GridPose], grid: GridCRS) -> str:
    """ODM's ``geo.txt``: the CRS, then ``name x y z yaw pitch roll [horz vert]`` (DJI gimbal angles)."""
    lines = [grid.label()]
    for p in poses:
        r = p.record
        ang = dji_from_paper(*r.angles_deg) if r.angles_deg is not None else (0.0, 0.0, 0.0)
        parts = [r.photo, _fmt_xy(grid, p.xyz[0]), _fmt_xy(grid, p.xyz[1]), f"{p.xyz[2]:.4f}",
                 *(f"{a:.6f}" for a in ang)]
        if r.accuracy_m is not None:
            parts += [f"{r.accuracy_m[0]:.4f}", f"{r.accuracy_m[1]:.4f}"]
        lines.append(" ".join(parts))
    return "\n".join(lines) + "\n"


CSV_COLUMNS = ("filename", "x", "y", "z", "omega", "phi", "kappa", "yaw_deg", "pitch_deg", "roll_deg",
               "gimbal_yaw_deg", "gimbal_pitch_deg", "gimbal_roll_deg", "std_yaw_deg", "std_pitch_deg",
               "std_roll_deg", "std_omega_deg", "std_phi_deg", "std_kappa_deg", "status")


def exterior_csv(poses: Sequence[GridPose], grid: GridCRS) -> str:
    """``exterior.csv``: one header row, then per photo the grid pose in degrees and the std of each angle."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)

    def f(v, fmt="{:.6f}"):
        return "" if v is None or not math.isfinite(v) else fmt.format(v)
    for p in poses:
        r = p.record
        opk = [math.degrees(a) for a in p.opk_rad] if p.opk_rad is not None else [None] * 3
        ypr = list(r.angles_deg) if r.angles_deg is not None else [None] * 3
        dji = list(dji_from_paper(*r.angles_deg)) if r.angles_deg is not None else [None] * 3
        std = list(r.std_deg) if r.std_deg is not None else [None] * 3
        sopk = list(p.opk_std_deg) if p.opk_std_deg is not None else [None] * 3
        w.writerow([r.photo, _fmt_xy(grid, p.xyz[0]), _fmt_xy(grid, p.xyz[1]), f"{p.xyz[2]:.4f}",
                    *(f(v, "{:.8f}") for v in opk), *(f(v) for v in ypr), *(f(v) for v in dji),
                    *(f(v) for v in std), *(f(v) for v in sopk), r.status])
    return buf.getvalue()


# --------------------------------------------------------------------------- the grid of a flight
def _placed(records: Sequence[PhotoRecord], statuses: Sequence[str]) -> list[PhotoRecord]:
    """The records an export may write (status asked, with a position); all placed ones if none is."""
    placed = [r for r in records if r.lat_deg is not None and r.lon_deg is not None]
    asked = [r for r in placed if r.status in statuses]
    return asked or placed


def _names(records: Sequence[PhotoRecord], n: int = 3) -> str:
    names = [r.photo for r in records]
    return ", ".join(names[:n]) + (f" and {len(names) - n} more" if len(names) > n else "")


def default_grid(records: Sequence[PhotoRecord], statuses: Sequence[str], source: str,
                 geoid_height_m: float | None = None) -> GridCRS:
    """The UTM zone of the photos to export (ellipsoidal heights): InputError when they lie in more than one,
    since one zone's grid puts the others' photos where no mapping tool expects them (millions of metres off)."""
    from .grid import grid_crs, utm_crs

    placed = _placed(records, statuses)
    if not placed:
        raise InputError(f"{source}: no result has a position")
    zones: dict[int, list[PhotoRecord]] = {}
    for r in placed:
        epsg = utm_crs(float(r.lat_deg), float(r.lon_deg)).to_epsg()  # type: ignore[arg-type]
        zones.setdefault(int(epsg or 0), []).append(r)
    if len(zones) > 1:
        parts = "; ".join(f"EPSG:{z}: {_names(rs)}" for z, rs in sorted(zones.items(), key=lambda kv: -len(kv[1])))
        raise InputError(f"{source}: the photos lie in {len(zones)} UTM zones ({parts}); one grid cannot hold them "
                         "all: give --crs (one whose area covers every photo), or export each zone's photos apart")
    return grid_crs(next(iter(zones)), geoid_height_m)


def area_warnings(records: Sequence[PhotoRecord], statuses: Sequence[str], grid: GridCRS) -> list[str]:
    """A warning naming the photos outside the CRS's area of use (pyproj's ``area_of_use``; none when the
    CRS states no area, as a bare PROJ string)."""
    area = grid.crs.area_of_use or grid.horizontal.area_of_use
    if area is None:
        return []
    w, s, e, n = area.bounds
    outside = []
    for r in _placed(records, statuses):
        lat, lon = float(r.lat_deg), float(r.lon_deg)  # type: ignore[arg-type]
        in_lon = w <= lon <= e if w <= e else (lon >= w or lon <= e)  # an area across the antimeridian
        if not (s <= lat <= n and in_lon):
            outside.append(r)
    if not outside:
        return []
    return [f"{len(outside)} photo(s) outside the area of use of {grid.label()} (lon {w:g}..{e:g}, lat {s:g}..{n:g}): "
            f"{_names(outside)}; their coordinates are the CRS's, but its scale and convergence there (export.json) "
            "may be far from what a mapping tool assumes"]


# --------------------------------------------------------------------------- the export
def check_out_dir(out_dir: str | Path, overwrite: bool) -> Path:
    """The output folder: new or empty, or (with ``overwrite``) anything; InputError otherwise.
    The temporary files of interrupted runs are removed first, and the run lock does not count
    (docs/long-runs.md)."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: --out must be a folder, and this is a file")
    if out.is_dir():
        remove_orphans(out)
    if out.is_dir() and not overwrite:
        others = sorted(p.name for p in out.iterdir() if p.name != LOCK_NAME)
        if others:
            raise InputError(f"{out}: the output folder holds other files ({', '.join(others[:3])}"
                             f"{' ...' if len(others) > 3 else ''}); give an empty folder or --overwrite")
    return out


def export(records: Sequence[PhotoRecord], fmt: str, grid: GridCRS, out_dir: str | Path,
           statuses: Sequence[str] = ("ok",), overwrite: bool = False, scale_heights: bool = True,
           warnings: Sequence[str] = ()) -> ExportReport:
    """Write ``records`` whose status is among ``statuses`` as ``fmt`` into ``out_dir`` (atomically, file by file).

    The listing ``export.json`` says what was exported and what was left out (and why).
    """
    if fmt not in FORMATS:
        raise InputError(f"--format must be one of {', '.join(FORMATS)}, not {fmt!r}")
    if fmt == "orthority" and not grid.is_projected:
        raise InputError(f"--crs {grid.label()} ({grid.horizontal.name}) is not projected: orthority needs a "
                         "projected CRS in metres (e.g. the photos' UTM zone)")
    out = check_out_dir(out_dir, overwrite)
    wanted = tuple(statuses)
    chosen: list[PhotoRecord] = []
    skipped: list[PhotoRecord] = []
    for r in records:
        if r.status not in wanted:
            skipped.append(r)
            continue
        why = ""
        if r.lat_deg is None or r.lon_deg is None or r.h_m is None:
            why = "no position"
        elif fmt in ("orthority", "csv") and r.angles_deg is None:
            why = "no angles"
        elif fmt == "orthority" and r.camera is None:
            why = r.note or "no camera (give --camera)"
        if why:
            skipped.append(PhotoRecord(**{**r.__dict__, "note": why}))
        else:
            chosen.append(r)
    names = [r.photo for r in chosen]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"two results name the same photo {dup[0]!r}: the exported files would mix them")
    poses = grid_poses(chosen, grid, scale_heights=scale_heights)
    texts: dict[str, str] = {}
    if fmt == "orthority":
        ids: dict[FrameCamera, str] = {}
        for r in chosen:
            assert r.camera is not None
            if r.camera not in ids:
                cid = camera_id(r.camera)
                ids[r.camera] = cid if cid not in ids.values() else f"{cid}_{len(ids)}"
        texts["int_param.yaml"] = interior_yaml({cid: cam for cam, cid in ids.items()})
        texts["ext_param.geojson"] = exterior_geojson(poses, grid, ids)
    elif fmt == "odm":
        texts["geo.txt"] = geo_txt(poses, grid)
    else:
        texts["exterior.csv"] = exterior_csv(poses, grid)
        texts["exterior.prj"] = grid.crs.to_wkt() + "\n"
    report = ExportReport(str(out), fmt, grid.label(), grid.height_datum, (*texts, LISTING), tuple(poses),
                          tuple(skipped), wanted, tuple(warnings))
    texts[LISTING] = json.dumps(report.as_dict(), indent=2, allow_nan=False) + "\n"
    with run_lock(out, "shoreviz export"):  # two exports into one folder do not mix their files
        for name, text in texts.items():
            atomic_write_text(out / name, text)
    return report
