"""A map grid at each camera: the CRS asked, heights in its datum, and the exact rotation from ENU to the grid.

A projected CRS's grid north is not true north (the meridian convergence) and its distances are
scaled (the scale factor k), both varying over the flight. :func:`grid_frames` therefore takes the
Jacobian of the projection at every camera (numerically, 1 m steps East and North, through pyproj),
and from it:

* the rotation from the local level frame (ENU, geodetic normal) to the grid axes: the polar
  factor of the 2x2 Jacobian (exact for a conformal projection, the nearest rotation otherwise),
  with the vertical unchanged;
* the scale factor k = sqrt(det J) (horizontal grid metres per true metre).

Heights (z): the ellipsoidal height on the CRS's datum when the CRS has no vertical part; the
vertical CRS's height when it has one (a compound CRS such as ``EPSG:32756+5711``), through PROJ's
geoid grid, or ``h - N`` with a geoid height N the user gives when that grid is not installed.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from pyproj import CRS, Transformer
from pyproj.transformer import TransformerGroup

from ..errors import InputError
from ..geo.crs import parse_crs
from ..geo.frames import ecef_from_geodetic, enu_from_ecef_rotation

WGS84_3D = CRS.from_epsg(4979)
ECEF = CRS.from_epsg(4978)
STEP_M = 1.0  # the numerical derivative's step (the grid is smooth at this scale: error ~1e-12)


@dataclass(frozen=True)
class GridCRS:
    """The output CRS split into its horizontal part and its heights."""

    crs: CRS  # as given (possibly compound)
    horizontal: CRS  # projected, geographic or geocentric
    vertical: CRS | None  # the vertical CRS of a compound CRS
    geoid_height_m: float | None = None  # N: z = h - N when the vertical CRS's grid is not installed

    @property
    def is_projected(self) -> bool:
        """Whether x, y are grid metres (a projected CRS)."""
        return bool(self.horizontal.is_projected)

    @property
    def height_datum(self) -> str:
        """What z is measured from, in words (for the files and the listing)."""
        if self.horizontal.is_geocentric:
            return "geocentric Z (ECEF, m)"
        if self.vertical is None:
            datum = self.horizontal.datum.name if self.horizontal.datum else "WGS 84"
            ell = self.horizontal.ellipsoid.name if self.horizontal.ellipsoid else "WGS 84"
            return f"ellipsoidal height (m) on {ell} ({datum})"
        how = "PROJ geoid grid" if self.geoid_height_m is None else f"h - N with N = {self.geoid_height_m:g} m given"
        return f"{self.vertical.name} ({how})"

    def label(self) -> str:
        """'EPSG:n' where the CRS has one, else its PROJ string; what the files' CRS line says."""
        auth = self.crs.to_authority()
        if auth is not None:
            return f"{auth[0]}:{auth[1]}"
        text = self.crs.to_string()
        return text if text else self.crs.to_wkt()


def grid_crs(text: str | int | CRS, geoid_height_m: float | None = None, what: str = "--crs") -> GridCRS:
    """Parse and check the output CRS (InputError naming ``what`` when unknown or unusable)."""
    crs = parse_crs(text, what)
    vertical = None
    horizontal = crs
    if crs.is_compound:
        subs = crs.sub_crs_list
        horizontal = subs[0]
        vertical = next((s for s in subs[1:] if s.is_vertical), None)
    elif crs.is_vertical:
        raise InputError(f"{what} {crs.to_string()}: a vertical CRS alone has no x, y; give a compound CRS "
                         "(e.g. EPSG:32756+5711)")
    if geoid_height_m is not None and vertical is None:
        raise InputError("--geoid-height goes with a CRS that has a vertical part (e.g. EPSG:32756+5711); "
                         f"{crs.name} has ellipsoidal heights")
    return GridCRS(crs, horizontal, vertical, geoid_height_m)


def _horizontal_transformer(grid: GridCRS) -> Transformer:
    h = grid.horizontal
    target = h if h.is_geocentric or len(h.axis_info) >= 3 else h.to_3d()
    return Transformer.from_crs(WGS84_3D, target, always_xy=True)


def _vertical_heights(grid: GridCRS, lon, lat, h_ell_target, h_wgs84) -> np.ndarray:
    """z in the vertical CRS: PROJ's best (grid) transformation, or h - N with the user's N."""
    if grid.geoid_height_m is not None:
        return np.asarray(h_ell_target, dtype=float) - float(grid.geoid_height_m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        group = TransformerGroup(WGS84_3D, grid.crs, always_xy=True)
    if not group.best_available or not group.transformers:
        missing = sorted({g.short_name for op in group.unavailable_operations for g in op.grids if not g.available})
        raise InputError(f"--crs {grid.label()}: the geoid model for {grid.vertical.name if grid.vertical else '?'} "
                         f"is not installed ({', '.join(missing) or 'no transformation'}); put it in PROJ's data "
                         "folder (see `projinfo --list-grids`), or give --geoid-height N (z = h - N)")
    t = group.transformers[0]
    vname = grid.vertical.name if grid.vertical else "heights"
    if "ballpark" in t.description.lower():
        raise InputError(f"--crs {grid.label()}: PROJ knows no geoid model for {vname} (only a ballpark "
                         f"transformation, which would write ellipsoidal heights as {vname}); give --geoid-height N "
                         "(z = h - N)")
    _, _, z = t.transform(lon, lat, h_wgs84)
    return np.asarray(z, dtype=float)


@dataclass(frozen=True, eq=False)
class GridFrames:
    """Per camera: coordinates in the CRS, and the ENU -> grid rotation and scale there."""

    xyz: np.ndarray  # (N, 3): x, y (grid or lon/lat), z in the height datum
    grid_from_enu: np.ndarray  # (N, 3, 3) rotation
    scale: np.ndarray  # (N,) horizontal grid scale factor k (1 for geographic/geocentric)
    convergence_deg: np.ndarray  # (N,) azimuth of grid north, clockwise from true north


def grid_frames(grid: GridCRS, lat_deg, lon_deg, h_m) -> GridFrames:
    """Coordinates, rotation and scale of the grid at each point (WGS84 lat, lon, ellipsoidal h)."""
    lat = np.atleast_1d(np.asarray(lat_deg, dtype=float))
    lon = np.atleast_1d(np.asarray(lon_deg, dtype=float))
    h = np.atleast_1d(np.asarray(h_m, dtype=float))
    n = len(lat)
    t = _horizontal_transformer(grid)
    x, y, z = (np.asarray(v, dtype=float) for v in t.transform(lon, lat, h))
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y)) and np.all(np.isfinite(z))):
        raise InputError(f"--crs {grid.label()}: the photos lie outside its area of use")
    if grid.vertical is not None:
        z = _vertical_heights(grid, lon, lat, z, h)
    xyz = np.column_stack([x, y, z])
    rot = np.tile(np.eye(3), (n, 1, 1))
    scale = np.ones(n)
    conv = np.zeros(n)
    if grid.horizontal.is_projected:
        # ENU steps of +-STEP_M East and North at each camera, through ECEF to geodetic, then the grid
        centre = ecef_from_geodetic(lat, lon, h)
        steps = []
        for i in range(n):
            r = enu_from_ecef_rotation(lat[i], lon[i], h[i])
            for d in (np.array([STEP_M, 0, 0]), np.array([-STEP_M, 0, 0]), np.array([0, STEP_M, 0]),
                      np.array([0, -STEP_M, 0])):
                steps.append(centre[i] + r.T @ d)
        pts = np.array(steps)
        back = Transformer.from_crs(ECEF, WGS84_3D, always_xy=True)
        plon, plat, ph = back.transform(pts[:, 0], pts[:, 1], pts[:, 2])
        gx, gy, _ = t.transform(plon, plat, ph)
        g = np.column_stack([gx, gy]).reshape(n, 4, 2)
        jac = np.empty((n, 2, 2))
        jac[:, :, 0] = (g[:, 0] - g[:, 1]) / (2 * STEP_M)  # d grid / d East
        jac[:, :, 1] = (g[:, 2] - g[:, 3]) / (2 * STEP_M)  # d grid / d North
        u, _, vt = np.linalg.svd(jac)
        q = u @ vt
        rot[:, :2, :2] = q
        scale = np.sqrt(np.abs(np.linalg.det(jac)))
        # grid north (0, 1) in ENU is q^T (0, 1): its azimuth from true north
        gn = np.einsum("nji,j->ni", q, np.array([0.0, 1.0]))
        conv = np.degrees(np.arctan2(gn[:, 0], gn[:, 1]))
    return GridFrames(xyz, rot, scale, conv)


def utm_crs(lat_deg: float, lon_deg: float) -> CRS:
    """The WGS 84 / UTM zone of a point (the default output CRS)."""
    zone = int((float(lon_deg) + 180.0) // 6.0) % 60 + 1
    return CRS.from_epsg((32600 if lat_deg >= 0 else 32700) + zone)
