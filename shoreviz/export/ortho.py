"""A photo orthorectified onto the water plane: the map grid, the pixel maps from the camera model, cv2.remap.

The output grid is north-up in a projected CRS (default: the photo's UTM zone), at a ground
resolution chosen from the photo: the footprint of one pixel where the optical axis meets the
plane (``range / f_px``), two significant digits; coarser when the grid would hold more than twice
the photo's pixels. Its extent covers the photo's footprint (rays
through the image border, cut at ``max_range_factor`` times the height above the plane for
oblique views) under every angle set asked, so the INS and the corrected orthophotos share one
grid and can be compared pixel for pixel.

The pixel maps are computed exactly (grid -> WGS84 through pyproj -> local level frame -> the
camera's :meth:`~shoreviz.cameras.frame.FrameCamera.project`, lens included) on a lattice every
``step_px`` output pixels (8) and interpolated bilinearly in between with ``cv2.resize`` (the maps are
smooth: the error is below 0.1 px, tested); ``cv2.remap`` then samples the photo.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from pyproj import Transformer

from ..cameras.frame import FrameCamera
from ..errors import InputError
from ..geo.frames import LocalFrame, camera_from_enu
from .grid import WGS84_3D, GridCRS

Progress = Callable[[int, int], None]  # (done, total) rows


@dataclass(frozen=True)
class OrthoGrid:
    """A north-up raster grid in a projected CRS: the west/north edges, the pixel size, the size."""

    grid: GridCRS
    west: float
    north: float
    gsd_m: float
    width_px: int
    height_px: int

    @property
    def transform(self) -> tuple[float, float, float, float, float, float]:
        """GDAL/rasterio affine (a, b, c, d, e, f): x = c + a col, y = f + e row (pixel corners)."""
        return (self.gsd_m, 0.0, self.west, 0.0, -self.gsd_m, self.north)

    def pixel_of(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Column, row (OpenCV convention: pixel (0, 0)'s centre at (0, 0)) of grid coordinates."""
        return ((np.asarray(x) - self.west) / self.gsd_m - 0.5, (self.north - np.asarray(y)) / self.gsd_m - 0.5)

    def xy_of(self, col, row) -> tuple[np.ndarray, np.ndarray]:
        """Grid coordinates of pixel centres (inverse of :meth:`pixel_of`)."""
        return (self.west + (np.asarray(col) + 0.5) * self.gsd_m, self.north - (np.asarray(row) + 0.5) * self.gsd_m)


def _to_grid(grid: GridCRS) -> Transformer:
    h = grid.horizontal
    return Transformer.from_crs(WGS84_3D, h if len(h.axis_info) >= 3 else h.to_3d(), always_xy=True)


def footprint_enu(camera: FrameCamera, angles_deg, dz_m: float, max_range_m: float, n: int = 33) -> np.ndarray:
    """Ground points (M, 2), local metres, where rays through the image border meet the plane (cut at a range)."""
    w, h = camera.width_px, camera.height_px
    t = np.linspace(0.0, 1.0, n)
    us = np.concatenate([t * w, np.full(n, w), (1 - t) * w, np.zeros(n)]) - 0.5
    vs = np.concatenate([np.zeros(n), t * h, np.full(n, h), (1 - t) * h]) - 0.5
    d = camera.ray(us, vs) @ camera_from_enu(*angles_deg)  # ENU directions (N, 3)
    down = d[:, 2] < -1e-9
    s = np.where(down, dz_m / np.where(down, d[:, 2], -1.0), np.inf)
    s = np.minimum(s, max_range_m / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9))
    return d[:, :2] * s[:, None]


def ground_resolution_m(camera: FrameCamera, angles_deg, height_above_plane_m: float) -> float:
    """One pixel's ground size where the optical axis meets the plane (the nadir GSD if it does not)."""
    axis = camera_from_enu(*angles_deg)[2]
    rng = height_above_plane_m / -axis[2] if axis[2] < -0.05 else height_above_plane_m
    gsd = rng / camera.focal_px
    digits = 1 - math.floor(math.log10(gsd))
    return math.floor(gsd * 10**digits) / 10**digits  # two significant digits, rounded down


def choose_grid(camera: FrameCamera, frame: LocalFrame, angle_sets: Sequence[tuple[float, float, float]],
                plane_height_m: float, grid: GridCRS, gsd_m: float | None = None, max_range_factor: float = 8.0,
                max_pixels: int | None = None) -> OrthoGrid:
    """The grid covering the photo's footprint under every angle set, at the photo's resolution.

    At most ``max_pixels`` (default twice the photo's): a wider footprint (oblique views, a grid
    not aligned with the photo) gets a coarser resolution rather than a huge file.
    """
    if max_pixels is None:
        max_pixels = 2 * camera.width_px * camera.height_px
    if not grid.is_projected:
        raise InputError(f"--crs {grid.label()} is not projected: an orthophoto needs a grid in metres")
    dz = plane_height_m - frame.h_m
    if dz >= -1.0:
        raise InputError(f"the camera ({frame.h_m:.2f} m) is not above the water plane ({plane_height_m:.2f} m)")
    if gsd_m is None:
        gsd_m = ground_resolution_m(camera, angle_sets[-1], -dz)
    if not gsd_m > 0:
        raise InputError(f"--gsd must be positive, not {gsd_m}")
    pts = np.vstack([footprint_enu(camera, a, dz, max_range_factor * -dz) for a in angle_sets])
    enu = np.column_stack([pts, np.full(len(pts), dz)])
    lat, lon, h = frame.geodetic_from_enu(enu)
    x, y, _ = _to_grid(grid).transform(np.ravel(lon), np.ravel(lat), np.ravel(h))
    x, y = np.asarray(x), np.asarray(y)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise InputError(f"--crs {grid.label()}: the photo lies outside its area of use")
    west = math.floor(x.min() / gsd_m) * gsd_m
    north = math.ceil(y.max() / gsd_m) * gsd_m
    w = int(math.ceil((x.max() - west) / gsd_m))
    hgt = int(math.ceil((north - y.min()) / gsd_m))
    if w * hgt > max_pixels:
        g = gsd_m * math.sqrt(w * hgt / max_pixels)
        digits = 1 - math.floor(math.log10(g))
        return choose_grid(camera, frame, angle_sets, plane_height_m, grid, math.ceil(g * 10**digits) / 10**digits,
                           max_range_factor, max_pixels)
    return OrthoGrid(grid, west, north, gsd_m, w, hgt)


def _nodes(n: int, r: int) -> np.ndarray:
    """Positions (in the finer level's indices) of the coarse nodes that :func:`_upsample` interpolates from.

    ``cv2.resize`` by ``r`` samples source index ``(i + 0.5) / r - 0.5``: node ``J`` (0 .. ceil(n/r) + 1, one
    beyond each edge) sits at fine index ``r (J - 1/2) - 1/2``.
    """
    return r * (np.arange(-(-n // r) + 2) - 0.5) - 0.5


def _upsample(a: np.ndarray, r: int, ny: int, nx: int) -> np.ndarray:
    """Bilinear values at fine indices 0 .. ny-1, 0 .. nx-1 of a coarse array sampled at :func:`_nodes`."""
    big = cv2.resize(a, (a.shape[1] * r, a.shape[0] * r), interpolation=cv2.INTER_LINEAR)
    return big[r:r + ny, r:r + nx]


def pixel_maps(camera: FrameCamera, frame: LocalFrame, angles_deg, plane_height_m: float, og: OrthoGrid,
               step_px: int = 8, enu_step: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """(map_u, map_v) float32 (H, W): the photo pixel that each output pixel sees on the plane.

    The camera model (lens included) is evaluated exactly on a lattice every ``step_px`` output pixels
    (one node beyond each edge) and interpolated bilinearly in between. The lattice's local (ENU)
    coordinates come from pyproj every ``enu_step`` lattice nodes, interpolated bilinearly between
    (the grid -> ENU map is affine to nanometres over such cells). Pixels whose ray misses the camera
    get -1e4 (outside).
    """
    fx = _nodes(og.width_px, step_px)  # output pixel of each lattice node
    fy = _nodes(og.height_px, step_px)
    cx = _nodes(len(fx), enu_step)  # lattice index of each coarse node
    cy = _nodes(len(fy), enu_step)
    cc, rr = np.meshgrid(step_px * (cx - 0.5) - 0.5, step_px * (cy - 0.5) - 0.5)  # their output pixels
    x, y = og.xy_of(cc.ravel(), rr.ravel())
    back = Transformer.from_crs(_to_grid(og.grid).target_crs, WGS84_3D, always_xy=True)
    lon, lat, _ = back.transform(x, y, np.full(x.shape, plane_height_m))
    enu_c = frame.enu_from_geodetic(np.asarray(lat), np.asarray(lon), np.full(x.shape, plane_height_m))
    enu = _upsample(enu_c.reshape(len(cy), len(cx), 3), enu_step, len(fy), len(fx)).reshape(-1, 3)
    u, v = camera.project(enu, camera_from_enu(*angles_deg)[None])
    u, v = u[0], v[0]
    bad = ~(np.isfinite(u) & np.isfinite(v))
    u[bad] = -1e4
    v[bad] = -1e4
    mu = _upsample(u.reshape(len(fy), len(fx)).astype(np.float32), step_px, og.height_px, og.width_px)
    mv = _upsample(v.reshape(len(fy), len(fx)).astype(np.float32), step_px, og.height_px, og.width_px)
    return mu, mv  # views with a row stride (cv2.remap takes them; a copy would cost as much as the resize)


def remap(image: np.ndarray, map_u: np.ndarray, map_v: np.ndarray, progress: Progress | None = None,
          strips: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """The orthophoto (H, W[, C]) and its valid mask (H, W) bool, in row strips (``progress`` after each)."""
    h = map_u.shape[0]
    out = np.zeros((h, map_u.shape[1]) + image.shape[2:], dtype=image.dtype)
    hi, wi = image.shape[:2]
    edges = np.linspace(0, h, strips + 1).astype(int)
    for k in range(strips):
        a, b = edges[k], edges[k + 1]
        if b > a:
            out[a:b] = cv2.remap(image, map_u[a:b], map_v[a:b], cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                                 borderValue=0).reshape(out[a:b].shape)
        if progress is not None:
            progress(int(b), h)
    valid = (map_u >= -0.5) & (map_u <= wi - 0.5) & (map_v >= -0.5) & (map_v <= hi - 0.5)
    return out, valid


def orthophoto(image: np.ndarray, camera: FrameCamera, frame: LocalFrame, angles_deg, plane_height_m: float,
               og: OrthoGrid, progress: Progress | None = None, step_px: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """The photo on the plane in the grid ``og`` under ``angles_deg``: (image, valid mask)."""
    if image.shape[0] != camera.height_px or image.shape[1] != camera.width_px:
        raise InputError(f"the photo is {image.shape[1]}x{image.shape[0]} but the camera is "
                         f"{camera.width_px}x{camera.height_px}")
    mu, mv = pixel_maps(camera, frame, angles_deg, plane_height_m, og, step_px)
    return remap(image, mu, mv, progress)


def lines_in_grid(lines_lonlat: Sequence[np.ndarray], og: OrthoGrid) -> list[np.ndarray]:
    """Chart lines (lon, lat) as (M, 2) float32 pixel polylines of the grid."""
    t = _to_grid(og.grid)
    out = []
    for line in lines_lonlat:
        a = np.asarray(line, dtype=float)
        if len(a) < 2:
            continue
        x, y, _ = t.transform(a[:, 0], a[:, 1], np.zeros(len(a)))
        c, r = og.pixel_of(np.asarray(x), np.asarray(y))
        out.append(np.column_stack([c, r]).astype(np.float32))
    return out


def ground_shift_m(camera: FrameCamera, frame: LocalFrame, before_deg, after_deg, plane_height_m: float,
                   points_enu: np.ndarray) -> np.ndarray:
    """How far (m, on the plane) each chart point's image lands from it with ``before_deg`` (``after_deg`` true).

    The point's pixel under ``after_deg``, cast back onto the plane with ``before_deg``: the chart line's
    offset in the INS orthophoto. NaN for points outside the photo.
    """
    p = np.asarray(points_enu, dtype=float)
    u, v = camera.project(p, camera_from_enu(*after_deg)[None])
    u, v = u[0], v[0]
    inside = camera.in_frame(u, v)
    out = np.full(len(p), np.nan)
    if not np.any(inside):
        return out
    d = camera.ray(u[inside], v[inside]) @ camera_from_enu(*before_deg)
    dz = plane_height_m - frame.h_m
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(d[:, 2] < -1e-9, dz / d[:, 2], np.nan)
    g = d[:, :2] * s[:, None]
    out[inside] = np.hypot(g[:, 0] - p[inside, 0], g[:, 1] - p[inside, 1])
    return out


def write_geotiff(path, image: np.ndarray, valid: np.ndarray, og: OrthoGrid) -> None:
    """A tiled GeoTIFF (JPEG in YCbCr, as orthophotos are kept) with the valid mask; written under a temporary name."""
    import os
    from pathlib import Path

    import rasterio
    from rasterio.errors import RasterioError
    from rasterio.transform import Affine

    from ..errors import OutputError
    from ..io import output_error, temp_path

    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise output_error(e, p) from e
    tmp = temp_path(p)  # GDAL creates it with the umask's mode; the project's name (docs/long-runs.md)
    bands = image if image.ndim == 3 else image[:, :, None]
    rgb = bands[:, :, ::-1] if bands.shape[2] == 3 else bands  # OpenCV's BGR -> RGB
    try:
        with rasterio.Env(GDAL_TIFF_INTERNAL_MASK=True), rasterio.open(
                tmp, "w", driver="GTiff", width=og.width_px, height=og.height_px, count=rgb.shape[2],
                dtype=rgb.dtype.name, crs=og.grid.horizontal.to_wkt(),
                transform=Affine(*og.transform), tiled=True, blockxsize=512, blockysize=512,
                compress="jpeg", jpeg_quality=90, num_threads="ALL_CPUS",
                photometric="YCBCR" if rgb.shape[2] == 3 else "MINISBLACK") as dst:
            dst.write(np.moveaxis(rgb, 2, 0))
            dst.write_mask(valid.astype(np.uint8) * 255)
        os.replace(tmp, p)
    except BaseException as e:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(e, OSError):
            raise output_error(e, p) from e
        if isinstance(e, RasterioError):  # GDAL's write errors (a full disk: "Free disk space available is ...")
            raise OutputError(f"{p.parent}: cannot write {p.name}: {str(e).splitlines()[0] if str(e) else e}") from e
        raise
