"""Exterior orientations (projection centres and camera rotations) from aerial-triangulation tools.

Every reader returns an :class:`ExteriorModel`: per photo (by file name) the projection centre in
ECEF (EPSG:4978, metres) and the rotation ``cam_from_ecef`` of a *vision* camera frame (x image
right, y image down, z optical axis; COLMAP's and OpenSfM's convention). The paper's camera rows
(:func:`shoreviz.geo.frames.camera_from_enu`: x right, y image-up, z optical axis) are
``diag(1, -1, 1) @ cam_from_enu`` (see :func:`paper_angles`).

Formats (``fmt``):

* ``colmap``: a COLMAP sparse model folder (``cameras``/``images``/``points3D`` as ``.txt`` or
  ``.bin``), read with pycolmap (``pip install 'shoreviz[at]'``); without pycolmap the text format
  is parsed directly. ``images.txt`` holds ``IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME``
  (world -> camera); the centre is C = -R^T t. A COLMAP model has no coordinate system of its own:
  ``crs`` (``--at-crs``) must say what its world coordinates are, e.g. ``EPSG:4978`` (ECEF) or a
  projected CRS with ellipsoidal heights (``EPSG:32615``).
* ``opensfm``: OpenSfM / OpenDroneMap ``reconstruction.json``: shots with ``rotation``
  (angle-axis, world -> camera) and ``translation`` in the topocentric frame (x East, y North,
  z Up) at ``reference_lla`` (in the reconstruction or a ``reference_lla.json`` beside it);
  C = -R^T t.
* ``odm``: ODM ``odm_report/shots.geojson``: per feature ``properties.filename``,
  ``properties.rotation`` (angle-axis, world -> camera, world axes = the projected CRS's grid:
  ``crs``, default the UTM zone of the first shot) and ``geometry.coordinates`` (lon, lat, height).
* ``csv``: a CSV with a header ``photo, x, y, z`` and optionally ``omega, phi, kappa`` (degrees;
  photogrammetric/Pix4D convention: ``R = Rx(omega) Ry(phi) Rz(kappa)`` turns the camera axes
  (x right, y image-up, z backwards, from the scene to the camera) into the CRS's axes) or
  ``yaw, pitch, roll`` (degrees, the paper's convention against the local ENU frame). ``x, y, z``
  are in ``crs`` (``--at-crs``, required): a geographic CRS takes ``x`` = longitude,
  ``y`` = latitude.

Heights are taken as ellipsoidal unless the CRS says otherwise (a 2-D CRS is promoted to 3-D with
ellipsoidal heights).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pyproj import CRS, Transformer

from ..errors import InputError
from ..geo.crs import parse_crs
from ..geo.frames import angles_from_camera_rotation, camera_from_enu, geodetic_from_ecef

__all__ = [
    "FORMATS",
    "VISION_FROM_PAPER",
    "ExteriorOrientation",
    "ExteriorModel",
    "parse_crs",
    "utm_crs",
    "enu_from_ecef",
    "ecef_from_crs",
    "read_exterior",
    "read_colmap",
    "read_opensfm",
    "read_odm_shots",
    "read_exterior_csv",
    "paper_angles",
    "cam_from_ecef_from_paper_angles",
]

FORMATS = ("colmap", "opensfm", "odm", "csv")
#: diag(1, -1, 1): the vision camera rows (x right, y down, z forward) from the paper's rows.
VISION_FROM_PAPER = np.diag([1.0, -1.0, 1.0])
ECEF = CRS.from_epsg(4978)


@dataclass(frozen=True)
class ExteriorOrientation:
    """One photo's exterior orientation from the AT: centre (ECEF, m) and optional rotation."""

    photo: str
    ecef_m: tuple[float, float, float]
    #: 3x3 rotation, rows = vision camera axes (x right, y down, z forward) in ECEF; None if the
    #: source has positions only.
    cam_from_ecef: tuple[tuple[float, ...], ...] | None = field(default=None, compare=False)

    def rotation(self) -> np.ndarray | None:
        """``cam_from_ecef`` as a numpy array (or None)."""
        return None if self.cam_from_ecef is None else np.asarray(self.cam_from_ecef, dtype=float)


@dataclass(frozen=True)
class ExteriorModel:
    """The exterior orientations of one AT model."""

    source: str
    format: str
    crs: str
    orientations: tuple[ExteriorOrientation, ...]

    def by_name(self) -> dict[str, ExteriorOrientation]:
        """{photo file name: orientation}."""
        return {o.photo: o for o in self.orientations}


# --------------------------------------------------------------------------- geodesy helpers
def _to_3d(crs: CRS) -> CRS:
    return crs if crs.is_geocentric or len(crs.axis_info) >= 3 else crs.to_3d()


def enu_from_ecef(lat_deg: float, lon_deg: float) -> np.ndarray:
    """Rows East, North, Up (geodetic normal) in ECEF at a latitude/longitude."""
    la, lo = math.radians(lat_deg), math.radians(lon_deg)
    sl, cl, sp, cp = math.sin(lo), math.cos(lo), math.sin(la), math.cos(la)
    return np.array([[-sl, cl, 0.0], [-sp * cl, -sp * sl, cp], [cp * cl, cp * sl, sp]])


def ecef_from_crs(crs: CRS, xyz) -> np.ndarray:
    """(N, 3) ECEF coordinates of points given in ``crs`` (x = lon, y = lat for geographic CRSs)."""
    pts = np.atleast_2d(np.asarray(xyz, dtype=float))
    if crs.is_geocentric:
        return pts.copy()
    t = Transformer.from_crs(_to_3d(crs), ECEF, always_xy=True)
    x, y, z = t.transform(pts[:, 0], pts[:, 1], pts[:, 2])
    out = np.column_stack([x, y, z])
    if not np.all(np.isfinite(out)):
        raise InputError(f"coordinates outside the area of {crs.name}: cannot convert them to ECEF")
    return out


def _ecef_axes_of_crs(crs: CRS, xyz) -> np.ndarray:
    """Rotation (3x3) whose columns are the CRS's x, y, z axes in ECEF at a point.

    The Jacobian of CRS -> ECEF by central differences (1 m, or 1e-5 deg for angular axes),
    made orthonormal by the polar decomposition (scale factor and tiny shear removed). For a
    geographic CRS the axes are East, North, Up.
    """
    p = np.asarray(xyz, dtype=float)
    if crs.is_geocentric:
        return np.eye(3)
    if crs.is_geographic:
        lat, lon = p[1], p[0]
        return enu_from_ecef(lat, lon).T
    cols = []
    for k in range(3):
        d = np.zeros(3)
        d[k] = 1.0
        a, b = ecef_from_crs(crs, [p + d, p - d])
        cols.append((a - b) / 2.0)
    u, _, vt = np.linalg.svd(np.column_stack(cols))
    return u @ vt


def _geodetic(ecef) -> tuple[float, float, float]:
    lat, lon, h = geodetic_from_ecef(np.asarray(ecef, dtype=float).reshape(1, 3))
    return float(np.ravel(lat)[0]), float(np.ravel(lon)[0]), float(np.ravel(h)[0])


def _rot_tuple(r: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(v) for v in row) for row in np.asarray(r, dtype=float))


def _rodrigues(v) -> np.ndarray:
    v = np.asarray(v, dtype=float).reshape(3)
    th = float(np.linalg.norm(v))
    if th < 1e-15:
        return np.eye(3)
    k = v / th
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(th) * kx + (1 - math.cos(th)) * kx @ kx


def paper_angles(cam_from_ecef: np.ndarray, ecef_m) -> tuple[float, float, float]:
    """(yaw, pitch, roll) in degrees, the paper's convention, of a vision-camera rotation."""
    lat, lon, _ = _geodetic(ecef_m)
    paper_rows = VISION_FROM_PAPER @ np.asarray(cam_from_ecef, dtype=float) @ enu_from_ecef(lat, lon).T
    return angles_from_camera_rotation(paper_rows)


def cam_from_ecef_from_paper_angles(yaw_deg: float, pitch_deg: float, roll_deg: float, ecef_m) -> np.ndarray:
    """Inverse of :func:`paper_angles`: the vision ``cam_from_ecef`` of paper angles at a point."""
    lat, lon, _ = _geodetic(ecef_m)
    return VISION_FROM_PAPER @ camera_from_enu(yaw_deg, pitch_deg, roll_deg) @ enu_from_ecef(lat, lon)


# --------------------------------------------------------------------------- readers
def read_exterior(path: str | os.PathLike, fmt: str | None = None, crs: str | CRS | None = None) -> ExteriorModel:
    """Read an AT model; ``fmt`` is guessed from the path when None (folder -> colmap,
    ``*.geojson`` -> odm, ``*.json`` -> opensfm, ``*.csv``/``*.txt`` -> csv)."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such AT model (file or folder)")
    if fmt is None:
        suffix = p.suffix.lower()
        fmt = ("colmap" if p.is_dir() else "odm" if suffix == ".geojson" else "opensfm" if suffix == ".json"
               else "csv" if suffix in (".csv", ".txt") else "")
        if not fmt:
            raise InputError(f"{p}: cannot tell the AT model's format; give --format {'|'.join(FORMATS)}")
    if fmt not in FORMATS:
        raise InputError(f"--format must be one of {', '.join(FORMATS)}, not {fmt!r}")
    if fmt == "colmap":
        return read_colmap(p, crs)
    if fmt == "opensfm":
        return read_opensfm(p)
    if fmt == "odm":
        return read_odm_shots(p, crs)
    return read_exterior_csv(p, crs)


def _need_crs(crs, p: Path, fmt: str) -> CRS:
    if crs is None:
        raise InputError(f"{p}: a {fmt} model has no georeference of its own: give --at-crs (e.g. EPSG:4978 for ECEF "
                         "coordinates, or the projected CRS of the model)")
    return parse_crs(crs, "--at-crs")


def _from_world(photo: str, centre_w: np.ndarray, cam_from_world: np.ndarray | None, crs: CRS) -> ExteriorOrientation:
    ecef = ecef_from_crs(crs, centre_w)[0]
    rot = None
    if cam_from_world is not None:
        rot = _rot_tuple(np.asarray(cam_from_world) @ _ecef_axes_of_crs(crs, centre_w).T)
    return ExteriorOrientation(photo, (float(ecef[0]), float(ecef[1]), float(ecef[2])), rot)


def _quat_to_matrix(qw: float, qx: float, qy: float, qz: float) -> np.ndarray:
    q = np.array([qw, qx, qy, qz], dtype=float)
    n = np.linalg.norm(q)
    if n == 0:
        raise ValueError("zero quaternion")
    w, x, y, z = q / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _colmap_text_images(p: Path) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, R cam_from_world, t) from ``images.txt`` (pycolmap-free fallback)."""
    out = []
    lines = [ln for ln in p.read_text(encoding="utf-8").splitlines() if ln.strip() and not ln.startswith("#")]
    for i in range(0, len(lines), 2):
        parts = lines[i].split()
        if len(parts) < 10:
            raise InputError(f"{p}: line {lines[i]!r} is not 'IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME'")
        try:
            qw, qx, qy, qz, tx, ty, tz = (float(v) for v in parts[1:8])
            r = _quat_to_matrix(qw, qx, qy, qz)
        except ValueError:
            raise InputError(f"{p}: bad numbers in {lines[i]!r}") from None
        out.append((" ".join(parts[9:]), r, np.array([tx, ty, tz])))
    return out


def read_colmap(path: str | os.PathLike, crs: str | CRS | None) -> ExteriorModel:
    """Exterior orientations of a COLMAP sparse model (text or binary) whose world is ``crs``."""
    p = Path(path)
    if not p.is_dir():
        raise InputError(f"{p}: a COLMAP model is a folder holding images.txt or images.bin")
    has_txt, has_bin = (p / "images.txt").is_file(), (p / "images.bin").is_file()
    if not (has_txt or has_bin):
        raise InputError(f"{p}: no images.txt or images.bin: not a COLMAP sparse model")
    world = _need_crs(crs, p, "COLMAP")
    entries: list[tuple[str, np.ndarray, np.ndarray]] = []
    try:
        import pycolmap
    except ImportError:
        if not has_txt:
            raise InputError(f"{p}: reading a binary COLMAP model needs pycolmap: pip install 'shoreviz[at]'") from None
        entries = _colmap_text_images(p / "images.txt")
    else:
        try:
            rec = pycolmap.Reconstruction(str(p))
        except Exception as e:  # pycolmap raises plain RuntimeError / ValueError on bad files
            raise InputError(f"{p}: cannot read the COLMAP model ({str(e).splitlines()[0] if str(e) else e})") from None
        for im in rec.images.values():
            if not im.has_pose:
                continue
            pose = im.cam_from_world() if callable(im.cam_from_world) else im.cam_from_world
            entries.append((im.name, np.asarray(pose.rotation.matrix()), np.asarray(pose.translation).reshape(3)))
    ors = []
    for name, r, t in entries:
        ors.append(_from_world(Path(name).name, -r.T @ t, r, world))
    if not ors:
        raise InputError(f"{p}: the COLMAP model has no registered images")
    return ExteriorModel(str(p), "colmap", world.to_string(), tuple(sorted(ors, key=lambda o: o.photo)))


def _reference_lla(data: dict, p: Path) -> tuple[float, float, float]:
    ref = data.get("reference_lla")
    if ref is None:
        side = p.parent / "reference_lla.json"
        if side.is_file():
            try:
                ref = json.loads(side.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError) as e:
                raise InputError(f"{side}: cannot read it ({e})") from None
    if not isinstance(ref, dict):
        raise InputError(f"{p}: no reference_lla (in the reconstruction or a reference_lla.json beside it): the "
                         "model has no georeference")
    try:
        return float(ref["latitude"]), float(ref["longitude"]), float(ref.get("altitude", 0.0))
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{p}: reference_lla must hold latitude, longitude, altitude") from None


def _load_json(p: Path):
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except OSError as e:
        raise InputError(f"{p}: cannot read it ({e.strerror or e})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"{p}: not valid JSON ({e})") from None


def read_opensfm(path: str | os.PathLike) -> ExteriorModel:
    """Exterior orientations from an OpenSfM / ODM ``reconstruction.json`` (all its reconstructions)."""
    p = Path(path)
    data = _load_json(p)
    recs = data if isinstance(data, list) else [data]
    if not recs or not all(isinstance(r, dict) for r in recs):
        raise InputError(f"{p}: not an OpenSfM reconstruction (a list of reconstructions with shots)")
    ors: dict[str, ExteriorOrientation] = {}
    for rec in recs:
        shots = rec.get("shots")
        if not isinstance(shots, dict):
            raise InputError(f"{p}: a reconstruction without 'shots': not an OpenSfM reconstruction.json")
        if not shots:
            continue
        lat, lon, alt = _reference_lla(rec if "reference_lla" in rec else data if isinstance(data, dict) else {}, p)
        origin = ecef_from_crs(CRS.from_epsg(4979), [[lon, lat, alt]])[0]
        enu = enu_from_ecef(lat, lon)
        for name, shot in shots.items():
            try:
                r = _rodrigues(shot["rotation"])
                t = np.asarray(shot["translation"], dtype=float).reshape(3)
            except (KeyError, TypeError, ValueError):
                raise InputError(f"{p}: shot {name!r} has no valid rotation/translation") from None
            c = -r.T @ t
            ecef = origin + enu.T @ c
            photo = Path(name).name
            if photo not in ors:  # like ODM, the first reconstruction holding a shot wins
                ors[photo] = ExteriorOrientation(photo, (float(ecef[0]), float(ecef[1]), float(ecef[2])),
                                                 _rot_tuple(r @ enu))
    if not ors:
        raise InputError(f"{p}: the reconstruction has no shots")
    return ExteriorModel(str(p), "opensfm", "topocentric ENU at reference_lla",
                         tuple(sorted(ors.values(), key=lambda o: o.photo)))


def utm_crs(lat: float, lon: float) -> CRS:
    """The WGS84 UTM zone's CRS (EPSG:326xx north, 327xx south) of a position in degrees."""
    zone = int((lon + 180.0) // 6.0) % 60 + 1
    return CRS.from_epsg((32600 if lat >= 0 else 32700) + zone)


def read_odm_shots(path: str | os.PathLike, crs: str | CRS | None = None) -> ExteriorModel:
    """Exterior orientations from ODM's ``shots.geojson``; rotations are against the grid of ``crs``
    (default the UTM zone of the first shot, as ODM's)."""
    p = Path(path)
    data = _load_json(p)
    feats = data.get("features") if isinstance(data, dict) else None
    if not isinstance(feats, list):
        raise InputError(f"{p}: not a GeoJSON FeatureCollection of shots")
    ors: list[ExteriorOrientation] = []
    grid: CRS | None = parse_crs(crs, "--at-crs") if crs is not None else None
    for k, f in enumerate(feats):
        try:
            props = f["properties"]
            name = Path(str(props["filename"])).name
            lon, lat, h = (float(v) for v in f["geometry"]["coordinates"][:3])
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{p}: feature {k} needs properties.filename and a Point geometry (lon, lat, height)") \
                from None
        if grid is None:
            grid = utm_crs(lat, lon)
        ecef = ecef_from_crs(CRS.from_epsg(4979), [[lon, lat, h]])[0]
        rot = None
        if "rotation" in props:
            try:
                r = _rodrigues(props["rotation"])
            except (TypeError, ValueError):
                raise InputError(f"{p}: feature {k} ({name}): rotation must be 3 numbers (angle-axis)") from None
            x, y, z = Transformer.from_crs(CRS.from_epsg(4979), _to_3d(grid), always_xy=True).transform(lon, lat, h)
            rot = _rot_tuple(r @ _ecef_axes_of_crs(grid, [x, y, z]).T)
        ors.append(ExteriorOrientation(name, (float(ecef[0]), float(ecef[1]), float(ecef[2])), rot))
    if not ors:
        raise InputError(f"{p}: no shots")
    return ExteriorModel(str(p), "odm", grid.to_string() if grid else "", tuple(sorted(ors, key=lambda o: o.photo)))


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


#: vision camera (x right, y down, z forward) from the photogrammetric camera (x right, y up, z back).
_VISION_FROM_PHOTOGRAMMETRIC = np.diag([1.0, -1.0, -1.0])


def opk_to_cam_from_world(omega_deg: float, phi_deg: float, kappa_deg: float) -> np.ndarray:
    """Vision ``cam_from_world`` of photogrammetric omega, phi, kappa (``R = Rx Ry Rz`` = world from camera)."""
    r = _rx(math.radians(omega_deg)) @ _ry(math.radians(phi_deg)) @ _rz(math.radians(kappa_deg))
    return _VISION_FROM_PHOTOGRAMMETRIC @ r.T


def read_exterior_csv(path: str | os.PathLike, crs: str | CRS | None) -> ExteriorModel:
    """Exterior orientations from a CSV ``photo, x, y, z[, omega, phi, kappa | yaw, pitch, roll]`` in ``crs``."""
    p = Path(path)
    world = _need_crs(crs, p, "CSV")
    try:
        text = p.read_text(encoding="utf-8-sig")
    except OSError as e:
        raise InputError(f"{p}: cannot read it ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise InputError(f"{p}: not an AT CSV (not UTF-8 text: byte {e.start})") from None
    sample = text[:4096]
    try:
        dialect: type[csv.Dialect] | csv.Dialect = csv.Sniffer().sniff(sample, delimiters=",;\t ")
    except csv.Error:
        dialect = csv.excel
    reader = csv.DictReader(io.StringIO(text), dialect=dialect)
    cols = {(c or "").strip().lower(): c for c in (reader.fieldnames or [])}
    for alias, name in (("name", "photo"), ("image", "photo"), ("imagename", "photo"), ("filename", "photo")):
        if name not in cols and alias in cols:
            cols[name] = cols[alias]
    missing = [c for c in ("photo", "x", "y", "z") if c not in cols]
    if missing:
        raise InputError(f"{p}: the CSV needs the columns photo, x, y, z (missing {', '.join(missing)})")
    kind = ("opk" if all(c in cols for c in ("omega", "phi", "kappa"))
            else "ypr" if all(c in cols for c in ("yaw", "pitch", "roll")) else None)
    ors = []
    for row in reader:
        try:
            photo = Path(row[cols["photo"]].strip()).name
            xyz = np.array([float(row[cols[c]]) for c in ("x", "y", "z")])
            names = ("omega", "phi", "kappa") if kind == "opk" else ("yaw", "pitch", "roll")
            angles = None if kind is None else [float(row[cols[c]]) for c in names]
        except (TypeError, ValueError, AttributeError):
            raise InputError(f"{p}, line {reader.line_num}: x, y, z and the angles must be numbers") from None
        if not (np.all(np.isfinite(xyz)) and all(math.isfinite(a) for a in angles or ())):
            # nan, inf: float() reads them; nan then failed in the CRS conversion, naming neither file nor line
            raise InputError(f"{p}, line {reader.line_num}: x, y, z and the angles must be finite numbers")
        try:
            if kind == "opk" and angles is not None:
                o = _from_world(photo, xyz, opk_to_cam_from_world(*angles), world)
            else:
                o = _from_world(photo, xyz, None, world)
        except InputError as e:  # outside the CRS's area: which file and line
            raise InputError(f"{p}, line {reader.line_num}: {e}") from None
        if kind == "ypr" and angles is not None:
            r = cam_from_ecef_from_paper_angles(angles[0], angles[1], angles[2], o.ecef_m)
            o = ExteriorOrientation(o.photo, o.ecef_m, _rot_tuple(r))
        ors.append(o)
    if not ors:
        raise InputError(f"{p}: the CSV has no rows")
    return ExteriorModel(str(p), "csv", world.to_string(), tuple(sorted(ors, key=lambda o: o.photo)))
