"""Independent renderer of drone photos over a chart, for benchmarking ``shoreviz correct``.

Independence: this module does not import shoreviz, and must not (tests/test_independent_renderers.py
checks it). It was written by a reviewer from the user docs (docs/conventions.md, docs/formats/camera.md)
and the design notes (sections 1-3) only, so that its habits are not those of shoreviz's own simulator
(shoreviz/synthetic/drone.py). Only numpy, cv2, pyproj, shapely and pyogrio.

What it models:

- camera: a pinhole, no distortion, fx, fy, principal point (W/2 + cx, H/2 + cy) in OpenCV pixel
  coordinates (pixel (0, 0)'s centre at (0, 0)); the camera axes from yaw, pitch, roll by the paper's
  eq. 6-8 with the parentheses restored (rows: image right, image up, optical axis, in ENU).
  ``write_camera`` writes the camera file ``correct --camera`` reads.
- world: the camera at ``agl`` metres above the water surface, which is at the ellipsoidal height
  ``shore_height`` (assumption: the chart's shoreline, COALNE at MHW, is the water line in the photo;
  default SHORE_H, the reviewer's MHW estimate for the two shared cells, from the geoid and MHW
  above NAVD88; the same value goes to ``correct --shore-height``). Each pixel's ray is traced to that
  surface, with Earth curvature by a Gaussian-radius drop. The chart's points are placed in the
  camera's ENU frame exactly (ECEF), at the shore height.
- land/water: the chart's LNDARE polygons are land, SLCONS polygons structures; line-charted SLCONS
  (width HORWID, else ``pier_width``) standing in the water get their full width about the line, on
  the land border they are painted on the land side only (the land/water edge stays on the charted
  line). SLCONS ruined (CONDTN 2) or always under water (WATLEV 3) are left out.
- appearance (APPEARANCES, and the ``app`` keys read in ``render``): water colour by depth (distance
  from land), directional waves with Fresnel and sun glint, whitecaps, surf; beaches (wet and dry
  sand, ragged), grass/soil texture; roads, buildings with roofs and shadows, boats with wakes and
  shadows, pier shadows, all projected exactly; low tide (``tide_offset``: the water line that many
  metres seaward of the chart's, wet sand between); haze with range, contrast, vignetting, blur, noise,
  JPEG quality. The horizon must not be in view.

``render_scene(cfg)`` returns the image (BGR uint8) and its truth (the pose, the camera, the shore
height, the per-pixel class map LABEL_WATER / LABEL_LAND / LABEL_STRUCTURE as drawn before the
objects: low tide's exposed sand is land).

    python benchmarks/independent/render_photo.py CONFIG.json OUT.jpg

CONFIG.json: {"chart": path, "lat", "lon", "agl": m above the water, "yaw", "pitch", "roll": deg,
"seed", "appearance": a key of APPEARANCES, "app": {overrides}, "camera": {"W", "H", "fx", "fy", "cx",
"cy"}, optional "shore_height", "sun_az", "sun_el"}. Writes OUT.jpg, OUT.camera.json and OUT.truth.json
(the truth without the class map).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import cv2
import numpy as np
import pyogrio.raw
import pyproj
import shapely
import shapely.affinity
from shapely import wkb

# Assumed ellipsoidal height (WGS84) of the chart's shoreline == the water surface in the photo.
# (ENC COALNE is charted at MHW; geoid NAVD88 ~ -33.4 m at Annapolis, ~ -22.8 m at Tacoma, MHW
# above NAVD88 ~ +0.3 m / +2.4 m.)  The same value is passed to correct as --shore-height.
SHORE_H = {"US5MD1MC": -33.1, "US5WA22M": -20.4}

DEFAULT_CAMERA = {"W": 4000, "H": 3000, "fx": 3650.0, "fy": 3650.0, "cx": 0.0, "cy": 0.0}
# the DJI Phantom 4 RTK-like camera of the reviewer's second batch
P4_CAMERA = {"W": 5472, "H": 3648, "fx": 3648.0, "fy": 3648.0, "cx": 25.0, "cy": -18.0}

# the reviewers' appearances (run.py, then run2.py's "x" variants and tides)
APPEARANCES: dict[str, dict] = {
    "normal": {},
    "lowcon": {"contrast": 0.35, "shallow": [95, 118, 108], "sand": [150, 148, 125], "sand_wet": [120, 122, 105],
               "blur": 1.4, "noise": 4.0, "glint": 0.2},
    "haze": {"haze": 0.6, "contrast": 0.8, "blur": 1.2},
    "waves": {"wave_amp": 3.5, "whitecaps": 0.12, "surf": 8.0, "glint": 1.0, "glint_width": 0.001},
    # sun_el is inert here, as in the reviewer's runs: render reads sun_az / sun_el from the config's top level
    "glint": {"glint": 1.0, "glint_width": 0.002, "sun_el": 75},
    "urban": {"beach_w": 1.0, "wet_w": 0.5, "n_buildings": 120, "n_roads": 6, "n_boats": 8},
    "xlowcon": {"contrast": 0.2, "shallow": [100, 118, 108], "sand": [140, 140, 122], "sand_wet": [118, 122, 108],
                "grass": [100, 115, 95], "blur": 1.5, "noise": 5.0, "glint": 0.1},
    "xhaze": {"haze": 1.5, "contrast": 0.7, "blur": 1.3},
    "xwaves": {"wave_amp": 6.0, "whitecaps": 0.25, "surf": 15.0, "glint": 1.0, "glint_width": 0.002},
    "xnoise": {"contrast": 0.5, "blur": 1.5, "noise": 9.0, "jpeg": 70},
    "tide6": {"tide_offset": 6.0},
    "tide3": {"tide_offset": 3.0},
}

LABEL_WATER, LABEL_LAND, LABEL_STRUCTURE = 0, 1, 2

LLA2ECEF = pyproj.Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)
A_WGS = 6378137.0
F_WGS = 1 / 298.257223563
E2 = F_WGS * (2 - F_WGS)


# ---------------------------------------------------------------- chart
def read_layer(path, layer):
    meta, _fids, geoms, fields = pyogrio.raw.read(path, layer=layer)
    names = list(meta["fields"])
    out = []
    for i, g in enumerate(geoms):
        if g is None:
            continue
        geom = wkb.loads(bytes(g))
        attrs = {n: fields[j][i] for j, n in enumerate(names)}
        out.append((geom, attrs))
    return out


_CHART_CACHE: dict[str, dict] = {}


def load_chart(path) -> dict:
    """{"land": LNDARE polygons, "slcons": [(geometry, attributes)], "coalne": lines} of an S-57 cell."""
    key = str(path)
    if key in _CHART_CACHE:
        return _CHART_CACHE[key]
    land = [g for g, a in read_layer(key, "LNDARE") if g.geom_type in ("Polygon", "MultiPolygon")]
    slc = []
    for g, a in read_layer(key, "SLCONS"):
        try:
            if int(a.get("CONDTN") or 0) == 2 or int(a.get("WATLEV") or 0) == 3:
                continue
        except (TypeError, ValueError):
            pass
        if g.geom_type in ("Point", "MultiPoint"):
            continue
        slc.append((g, a))
    coal = [g for g, a in read_layer(key, "COALNE")]
    ch = {"land": land, "slcons": slc, "coalne": coal}
    _CHART_CACHE[key] = ch
    return ch


def shore_height(cfg: dict) -> float:
    """The config's ``shore_height``, else SHORE_H of its chart's cell name."""
    if cfg.get("shore_height") is not None:
        return float(cfg["shore_height"])
    return SHORE_H[Path(cfg["chart"]).stem]


# ---------------------------------------------------------------- geodesy / camera
def enu_rot(lat, lon):
    la, lo = math.radians(lat), math.radians(lon)
    e = np.array([-math.sin(lo), math.cos(lo), 0.0])
    n = np.array([-math.sin(la) * math.cos(lo), -math.sin(la) * math.sin(lo), math.cos(la)])
    u = np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])
    return np.vstack([e, n, u])


def gaussian_radius(lat):
    s = math.sin(math.radians(lat))
    M = A_WGS * (1 - E2) / (1 - E2 * s * s) ** 1.5
    N = A_WGS / math.sqrt(1 - E2 * s * s)
    return math.sqrt(M * N)


def cam_rows(yaw, pitch, roll):
    """Paper eq. 6-8 (NOTES section 1): rows e1c (image right), e2c (image up), e3c (optical axis) in ENU."""
    p, t, f = map(math.radians, (yaw, pitch, roll))
    sp, cp, st, ct, sf, cf = math.sin(p), math.cos(p), math.sin(t), math.cos(t), math.sin(f), math.cos(f)
    e1 = [cp * cf + sp * st * sf, -sp * cf + cp * st * sf, -ct * sf]
    e2 = [sp * ct, cp * ct, st]
    e3 = [-cp * sf + sp * st * cf, sp * sf + cp * st * cf, -ct * cf]
    return np.array([e1, e2, e3])


class Scene:
    """A camera at (lat, lon, h ellipsoidal) with yaw, pitch, roll over water at the ellipsoidal height hs."""

    def __init__(self, lat, lon, h, yaw, pitch, roll, hs, W=4000, H=3000, fx=3650.0, fy=3650.0, cx=0.0, cy=0.0):
        self.lat, self.lon, self.h = lat, lon, h
        self.hs = hs
        self.W, self.H, self.fx, self.fy, self.cx, self.cy = W, H, fx, fy, cx, cy
        self.M = cam_rows(yaw, pitch, roll)
        self.Renu = enu_rot(lat, lon)
        self.cam_ecef = np.array(LLA2ECEF.transform(lon, lat, h))
        self.R = gaussian_radius(lat)
        self.u0 = W / 2 + cx  # OpenCV pixel coords, pixel (0,0) centre at (0,0)
        self.v0 = H / 2 + cy

    def lla_to_enu(self, lon, lat, z):
        """lon/lat (at height z) -> ENU relative to the camera."""
        x, y, zz = LLA2ECEF.transform(np.asarray(lon, float), np.asarray(lat, float),
                                      np.broadcast_to(np.asarray(z, float), np.shape(lon)))
        d = np.stack([x, y, zz], -1) - self.cam_ecef
        return d @ self.Renu.T

    def geom_to_enu(self, g):
        """shapely geometry in lon/lat -> shapely geometry in local E,N (points at the shore height)."""
        def f(coords):
            enu = self.lla_to_enu(coords[:, 0], coords[:, 1], self.hs)
            return enu[:, :2]
        return shapely.transform(g, f)

    def project(self, enu):
        c = enu @ self.M.T
        z = c[..., 2]
        u = self.u0 + self.fx * c[..., 0] / z
        v = self.v0 - self.fy * c[..., 1] / z
        return u, v, z

    def pixel_rays(self, step=1):
        us = np.arange(0, self.W, step, dtype=np.float64)
        vs = np.arange(0, self.H, step, dtype=np.float64)
        U, V = np.meshgrid(us, vs)
        c1 = (U - self.u0) / self.fx
        c2 = -(V - self.v0) / self.fy
        # d = c1 e1 + c2 e2 + 1 e3  (rows orthonormal)
        M = self.M
        d = [c1 * M[0, k] + c2 * M[1, k] + M[2, k] for k in range(3)]
        return d

    def ground(self, step=1, height_above_water=0.0):
        """Each pixel's ray hit on the surface at ellipsoidal height hs (+ curvature drop)."""
        dx, dy, dz = self.pixel_rays(step)
        dU = self.hs + height_above_water - self.h
        with np.errstate(divide="ignore", invalid="ignore"):
            t = dU / dz
            for _ in range(3):
                horiz2 = t * t * (dx * dx + dy * dy)
                t = (dU - horiz2 / (2 * self.R)) / dz
        t = np.where(dz < 0, t, np.nan)
        return t * dx, t * dy, t, (dx, dy, dz)

    def enu_surface_up(self, E, N, above=0.0):
        return self.hs + above - self.h - (E * E + N * N) / (2 * self.R)


def scene(cfg: dict) -> Scene:
    """The :class:`Scene` of a config."""
    hs = shore_height(cfg)
    c = {**DEFAULT_CAMERA, **cfg.get("camera", {})}
    return Scene(cfg["lat"], cfg["lon"], hs + cfg["agl"], cfg["yaw"], cfg["pitch"], cfg["roll"], hs,
                 W=int(c["W"]), H=int(c["H"]), fx=c["fx"], fy=c["fy"], cx=c["cx"], cy=c["cy"])


# ---------------------------------------------------------------- noise
class Noise:
    """Tiled value noise on the ground (metres), and its fractal sum."""

    def __init__(self, rng, n=512):
        self.grids = [rng.random((n, n), dtype=np.float32) for _ in range(8)]
        self.n = n

    def __call__(self, E, N, scale, k=0, interp=cv2.INTER_CUBIC):
        g = self.grids[k % len(self.grids)]
        mx = np.mod(E / scale, self.n).astype(np.float32)
        my = np.mod(N / scale, self.n).astype(np.float32)
        return cv2.remap(g, mx, my, interp, borderMode=cv2.BORDER_WRAP)

    def fbm(self, E, N, scale, octaves=4, k=0):
        s, a, tot, out = scale, 1.0, 0.0, None
        for o in range(octaves):
            v = self(E, N, s, k + o)
            out = v * a if out is None else out + v * a
            tot += a
            s /= 2.0
            a *= 0.5
        return out / tot


def smoothstep(a, b, x):
    t = np.clip((x - a) / (b - a), 0, 1)
    return t * t * (3 - 2 * t)


def lerp(c0, c1, t):
    c0 = np.asarray(c0, np.float32)
    c1 = np.asarray(c1, np.float32)
    return c0 + (c1 - c0) * t[..., None]


# ---------------------------------------------------------------- render
def render(cfg: dict, app: dict):
    """(image RGB uint8, class map, stats) of one scene config with the appearance dict ``app``."""
    rng = np.random.default_rng(cfg.get("seed", 0))
    chart = load_chart(cfg["chart"])
    sc = scene(cfg)
    hs = sc.hs
    W, H = sc.W, sc.H
    E, N, T, (dx, dy, dz) = sc.ground()
    valid = np.isfinite(E)
    if not valid.all():
        raise ValueError("horizon in view: not supported")
    # footprint bounds in metric
    e0, e1, n0, n1 = float(E.min()) - 30, float(E.max()) + 30, float(N.min()) - 30, float(N.max()) + 30
    foot = shapely.box(e0, n0, e1, n1)
    # approximate lon/lat box to pre-select chart features
    inv = pyproj.Transformer.from_crs("EPSG:4978", "EPSG:4979", always_xy=True)
    cornersE = np.array([e0, e1, e1, e0])
    cornersN = np.array([n0, n0, n1, n1])
    ecef = np.stack([cornersE, cornersN, np.zeros(4)], -1) @ sc.Renu + sc.cam_ecef
    lo, la, _ = inv.transform(ecef[:, 0], ecef[:, 1], ecef[:, 2])
    llbox = shapely.box(min(lo) - 0.002, min(la) - 0.002, max(lo) + 0.002, max(la) + 0.002)

    land_parts = []
    for g in chart["land"]:
        if g.intersects(llbox):
            land_parts.append(sc.geom_to_enu(g.intersection(llbox)))
    land = shapely.union_all(land_parts).intersection(foot) if land_parts else shapely.Polygon()
    struct_parts = []
    seawall_parts = []
    for g, a in chart["slcons"]:
        if not g.intersects(llbox):
            continue
        ge = sc.geom_to_enu(g)
        if g.geom_type in ("Polygon", "MultiPolygon"):
            struct_parts.append(ge)
        else:
            try:
                w = float(a.get("HORWID") or 0)
            except (TypeError, ValueError):
                w = 0
            if not w or not np.isfinite(w) or w <= 0:
                w = cfg.get("pier_width", 4.0)
            seawall_parts.append((ge, w))
    # line-charted SLCONS: the part standing out in the water (a pier) gets its full width around the
    # charted line; the part on the land border (a seawall / quay edge) is painted on the land side only,
    # so the water/land edge stays on the charted line.
    land_b = land.buffer(1.0)
    for ge, w in seawall_parts:
        out = ge.difference(land_b)
        on = ge.intersection(land_b)
        if not out.is_empty:
            struct_parts.append(out.buffer(w / 2, cap_style="flat", join_style="mitre"))
        if not on.is_empty:
            struct_parts.append(on.buffer(w / 2, cap_style="flat").intersection(land))
    struct = shapely.union_all(struct_parts).intersection(foot) if struct_parts else shapely.Polygon()
    shapely.prepare(land)
    shapely.prepare(struct)
    Ef, Nf = E.ravel(), N.ravel()
    is_land = shapely.contains_xy(land, Ef, Nf).reshape(E.shape) if not land.is_empty else np.zeros(E.shape, bool)
    is_struct = (shapely.contains_xy(struct, Ef, Nf).reshape(E.shape) if not struct.is_empty
                 else np.zeros(E.shape, bool))
    is_water = ~(is_land | is_struct)

    # metric raster for distance fields (0.25 m)
    res = 0.25
    mw, mh = int((e1 - e0) / res) + 1, int((n1 - n0) / res) + 1

    def raster(geom):
        img = np.zeros((mh, mw), np.uint8)
        if geom.is_empty:
            return img
        polys = [geom] if geom.geom_type == "Polygon" else list(getattr(geom, "geoms", []))
        for p in polys:
            if p.geom_type != "Polygon" or p.is_empty:
                continue
            ext = np.array(p.exterior.coords)
            pts = np.stack([(ext[:, 0] - e0) / res, (n1 - ext[:, 1]) / res], -1)
            cv2.fillPoly(img, [np.round(pts * 16).astype(np.int32)], 255, cv2.LINE_8, 4)
            for hole in p.interiors:
                ho = np.array(hole.coords)
                pts = np.stack([(ho[:, 0] - e0) / res, (n1 - ho[:, 1]) / res], -1)
                cv2.fillPoly(img, [np.round(pts * 16).astype(np.int32)], 0, cv2.LINE_8, 4)
        return img

    land_r = raster(land)
    solid_r = np.maximum(land_r, raster(struct))
    d_in_land = cv2.distanceTransform((land_r > 0).astype(np.uint8), cv2.DIST_L2, 5) * res
    d_in_water = cv2.distanceTransform((solid_r == 0).astype(np.uint8), cv2.DIST_L2, 5) * res
    mx = ((E - e0) / res).astype(np.float32)
    my = ((n1 - N) / res).astype(np.float32)
    dl = cv2.remap(d_in_land, mx, my, cv2.INTER_LINEAR)
    dwat = cv2.remap(d_in_water, mx, my, cv2.INTER_LINEAR)

    noise = Noise(rng)
    tide = app.get("tide_offset", 0.0)
    if tide > 0:
        # low tide: the water line lies `tide` m seaward of the charted shoreline; exposed wet sand between
        exposed = is_water & (dwat < tide)
        is_water = is_water & ~exposed
        is_land = is_land | exposed
        dl = np.where(exposed, 0.0, dl + tide).astype(np.float32)
    labels = np.where(is_struct, LABEL_STRUCTURE, np.where(is_land, LABEL_LAND, LABEL_WATER)).astype(np.uint8)

    # ---- water
    deep = np.array(app.get("deep", [28, 62, 88]), np.float32)
    shallow = np.array(app.get("shallow", [70, 120, 110]), np.float32)
    depth_t = 1 - np.exp(-dwat / app.get("depth_scale", 25.0))
    depth_t = np.clip(depth_t + 0.15 * (noise.fbm(E, N, 30.0, 3, k=1) - 0.5), 0, 1)
    wcol = lerp(shallow, deep, depth_t)
    # waves: directional height field
    wave_amp = app.get("wave_amp", 1.0)
    wdir = math.radians(rng.uniform(0, 360))
    hx = np.zeros_like(E, dtype=np.float32)
    hy = np.zeros_like(E, dtype=np.float32)
    for _ in range(5):
        lam = rng.uniform(1.5, 9.0)
        ang = wdir + rng.normal(0, 0.5)
        ax, ay = math.cos(ang), math.sin(ang)
        ph = rng.uniform(0, 2 * math.pi)
        k = 2 * math.pi / lam
        arg = k * (ax * E + ay * N) + ph
        s = (0.06 * wave_amp) * np.cos(arg).astype(np.float32)
        hx += s * ax
        hy += s * ay
    nz = noise(E, N, 1.2, k=2) - noise(E + 0.6, N, 1.2, k=2)
    nzy = noise(E, N, 1.2, k=2) - noise(E, N + 0.6, 1.2, k=2)
    hx += 0.12 * wave_amp * nz
    hy += 0.12 * wave_amp * nzy
    # normal ~ (-hx, -hy, 1)
    nrm = np.sqrt(hx * hx + hy * hy + 1)
    nxw, nyw, nzw = -hx / nrm, -hy / nrm, 1 / nrm
    sun_az = math.radians(cfg.get("sun_az", rng.uniform(0, 360)))
    sun_el = math.radians(cfg.get("sun_el", rng.uniform(30, 65)))
    sun = np.array([math.sin(sun_az) * math.cos(sun_el), math.cos(sun_az) * math.cos(sun_el), math.sin(sun_el)])
    dn = dx * nxw + dy * nyw + dz * nzw
    rx, ry, rz = dx - 2 * dn * nxw, dy - 2 * dn * nyw, dz - 2 * dn * nzw
    cosg = np.clip(rx * sun[0] + ry * sun[1] + rz * sun[2], -1, 1)
    glint = np.exp(-(1 - cosg) / app.get("glint_width", 0.0004)) * app.get("glint", 0.6)
    fres = 0.02 + 0.98 * (1 - np.clip(-dn, 0, 1)) ** 5
    sky = np.array([150, 175, 200], np.float32)
    shade = (0.85 + 0.6 * (nxw * sun[0] + nyw * sun[1]))[..., None]
    water = wcol * shade * (1 - fres[..., None]) + sky * fres[..., None] + 255 * glint[..., None]
    # whitecaps and surf
    if app.get("whitecaps", 0) > 0:
        wc = noise.fbm(E, N, 3.0, 3, k=3)
        foam = smoothstep(1 - app["whitecaps"], 1 - app["whitecaps"] + 0.05, wc)
        water = water * (1 - foam[..., None] * 0.8) + 235 * foam[..., None] * 0.8
    if app.get("surf", 0) > 0:
        band = app["surf"]
        f = np.exp(-((dwat - band * 0.5) / (band * 0.4)) ** 2) * smoothstep(0.35, 0.7, noise.fbm(E, N, 2.0, 3, k=4))
        water = water * (1 - f[..., None] * 0.7) + 230 * f[..., None] * 0.7

    # ---- land
    beach_w = app.get("beach_w", rng.uniform(4, 12))
    wet_w = app.get("wet_w", rng.uniform(1.5, 3.5))
    sand_dry = np.array(app.get("sand", [205, 190, 150]), np.float32)
    sand_wet = np.array(app.get("sand_wet", [150, 135, 100]), np.float32)
    grass = np.array(app.get("grass", [80, 115, 55]), np.float32)
    soil = np.array([120, 100, 75], np.float32)
    gt = noise.fbm(E, N, 8.0, 4, k=5)
    landcol = lerp(grass, soil, smoothstep(0.55, 0.75, gt))
    landcol *= (0.8 + 0.4 * noise.fbm(E, N, 0.6, 3, k=6))[..., None]
    # beach: soft wet/dry boundary ~2 m wide, ragged
    jitter = 2.0 * (noise.fbm(E, N, 6.0, 3, k=7) - 0.5)
    wet_t = smoothstep(wet_w - 1.0, wet_w + 1.0, dl + jitter)
    sandc = lerp(sand_wet, sand_dry, wet_t) * (0.92 + 0.16 * noise(E, N, 0.3, k=0))[..., None]
    veg_t = smoothstep(beach_w - 1.5, beach_w + 1.5, dl + 2 * jitter)
    ground = sandc * (1 - veg_t[..., None]) + landcol * veg_t[..., None]

    # ---- compose base
    img = np.where(is_water[..., None], water, ground)
    pier_col = np.array(app.get("pier", [165, 160, 150]), np.float32)
    pc = pier_col * (0.9 + 0.2 * noise(E, N, 0.4, k=1))[..., None]
    img = np.where(is_struct[..., None], pc, img)
    img = img.astype(np.float32)

    # ---- objects drawn in image space (projected exactly)
    land_inner = land.buffer(-(beach_w + 6)) if not land.is_empty else land
    water_geom = foot.difference(shapely.union_all([land, struct]).buffer(8))
    shadow_dir = -np.array([sun[0], sun[1]]) / max(math.tan(sun_el), 0.2)

    def poly_img(pts_en, up_above):
        up = sc.enu_surface_up(pts_en[:, 0], pts_en[:, 1], up_above)
        enu = np.stack([pts_en[:, 0], pts_en[:, 1], up], -1)
        u, v, z = sc.project(enu)
        if (z <= 0).any():
            return None
        return np.round(np.stack([u, v], -1) * 16).astype(np.int32)

    def fill(pts_en, up, colour, alpha=1.0):
        nonlocal img
        p = poly_img(pts_en, up)
        if p is None:
            return
        if alpha >= 1:
            cv2.fillPoly(img, [p], [float(c) for c in colour], cv2.LINE_AA, 4)
        else:
            ov = img.copy()
            cv2.fillPoly(ov, [p], [float(c) for c in colour], cv2.LINE_AA, 4)
            img = img * (1 - alpha) + ov * alpha

    def rect(cxe, cye, L, Wd, ang):
        ca, sa = math.cos(ang), math.sin(ang)
        loc = np.array([[-L / 2, -Wd / 2], [L / 2, -Wd / 2], [L / 2, Wd / 2], [-L / 2, Wd / 2]])
        return np.stack([cxe + loc[:, 0] * ca - loc[:, 1] * sa, cye + loc[:, 0] * sa + loc[:, 1] * ca], -1)

    # roads on land
    if not land_inner.is_empty:
        shapely.prepare(land_inner)
        for _ in range(app.get("n_roads", 3)):
            p0 = np.array([rng.uniform(e0, e1), rng.uniform(n0, n1)])
            ang = rng.uniform(0, math.pi)
            line = shapely.LineString([p0 - 600 * np.array([math.cos(ang), math.sin(ang)]),
                                       p0 + 600 * np.array([math.cos(ang), math.sin(ang)])])
            road = line.buffer(rng.uniform(2.5, 4.5), cap_style="flat").intersection(land_inner)
            for pg in getattr(road, "geoms", [road]):
                if pg.geom_type == "Polygon" and not pg.is_empty:
                    fill(np.array(pg.exterior.coords), 0.0, [95, 95, 98])
        # buildings with shadows
        nb = app.get("n_buildings", 40)
        for _ in range(nb * 6):
            if nb <= 0:
                break
            c = np.array([rng.uniform(e0, e1), rng.uniform(n0, n1)])
            L, Wd, ang = rng.uniform(6, 25), rng.uniform(5, 15), rng.uniform(0, math.pi)
            r = rect(c[0], c[1], L, Wd, ang)
            if not land_inner.contains(shapely.Polygon(r)):
                continue
            hgt = rng.uniform(3, 12)
            fill(r + shadow_dir * hgt, 0.0, [40, 45, 40], alpha=0.6)
            roof = rng.choice([[160, 70, 60], [120, 120, 125], [200, 200, 195], [90, 60, 50], [60, 70, 90]])
            fill(r, hgt, np.array(roof) * rng.uniform(0.85, 1.1))
            nb -= 1
    # boats on water
    if not water_geom.is_empty:
        shapely.prepare(water_geom)
        nboat = app.get("n_boats", 3)
        for _ in range(nboat * 20):
            if nboat <= 0:
                break
            c = np.array([rng.uniform(e0, e1), rng.uniform(n0, n1)])
            L = rng.uniform(5, 14)
            Wd = L * rng.uniform(0.3, 0.4)
            ang = rng.uniform(0, 2 * math.pi)
            hull = rect(c[0], c[1], L, Wd, ang)
            bow = c + np.array([math.cos(ang), math.sin(ang)]) * L * 0.7
            hullp = np.vstack([hull[:2], bow[None], hull[2:]])
            if not water_geom.contains(shapely.Polygon(hullp).buffer(3)):
                continue
            # wake
            wake = rect(c[0] - math.cos(ang) * L * 1.6, c[1] - math.sin(ang) * L * 1.6, L * 2.2, Wd * 1.3, ang)
            fill(wake, 0.0, [215, 225, 225], alpha=0.35)
            fill(hullp + shadow_dir * 1.5, 0.0, [15, 25, 35], alpha=0.5)
            fill(hullp, 1.0, [240, 240, 235] if rng.random() < 0.7 else [180, 40, 30])
            fill(rect(c[0], c[1], L * 0.4, Wd * 0.6, ang), 2.0, [200, 200, 205])
            nboat -= 1
    # pier shadows on water side: darker band along structures
    if not struct.is_empty:
        sh = shapely.affinity.translate(struct, *(shadow_dir * 1.2)).difference(struct).difference(land)
        for pg in getattr(sh, "geoms", [sh]):
            if pg.geom_type == "Polygon" and not pg.is_empty and pg.area > 0.5:
                fill(np.array(pg.exterior.coords), 0.0, [20, 30, 40], alpha=0.45)

    # ---- atmosphere / optics
    haze = app.get("haze", 0.0)
    if haze > 0:
        rng_m = T * np.sqrt(dx * dx + dy * dy + dz * dz)
        a = 1 - np.exp(-haze * rng_m / 100.0)
        img = img * (1 - a[..., None]) + np.array([200, 205, 210], np.float32) * a[..., None]
    contrast = app.get("contrast", 1.0)
    if contrast != 1.0:
        m = img.reshape(-1, 3).mean(0)
        img = m + (img - m) * contrast
    if app.get("vignette", 0.3) > 0:
        U, V = np.meshgrid(np.arange(W, dtype=np.float32), np.arange(H, dtype=np.float32))
        r2 = ((U - W / 2) ** 2 + (V - H / 2) ** 2) / (sc.fx ** 2)
        img *= (1 / (1 + r2) ** 2 * 1.0)[..., None] ** app.get("vignette", 0.3)
    blur = app.get("blur", 1.0)
    img = cv2.GaussianBlur(img, (0, 0), blur)
    img += rng.normal(0, app.get("noise", 3.0), img.shape).astype(np.float32)
    img = np.clip(img, 0, 255).astype(np.uint8)
    stats = {"land_share": float(is_land.mean()), "struct_share": float(is_struct.mean()),
             "footprint_m": [e1 - e0 - 60, n1 - n0 - 60], "shore_h": hs, "alt": sc.h}
    return img, labels, stats


def appearance(cfg: dict) -> dict:
    """The appearance dict of a config: APPEARANCES[cfg["appearance"]], then cfg["app"]."""
    return {**APPEARANCES[cfg.get("appearance", "normal")], **cfg.get("app", {})}


def render_scene(cfg: dict) -> tuple[np.ndarray, dict]:
    """(image BGR uint8, truth) of one scene config (see the module docstring).

    truth: the pose (lat, lon, alt ellipsoidal, agl, yaw, pitch, roll), ``shore_height``, the camera,
    ``jpeg`` (the appearance's quality), ``stats`` and ``labels`` (per pixel, H x W).
    """
    app = appearance(cfg)
    img, labels, stats = render(cfg, app)
    hs = shore_height(cfg)
    truth = {"chart": str(cfg["chart"]), "lat": cfg["lat"], "lon": cfg["lon"], "alt": hs + cfg["agl"],
             "agl": cfg["agl"], "yaw": cfg["yaw"], "pitch": cfg["pitch"], "roll": cfg["roll"], "shore_height": hs,
             "camera": {**DEFAULT_CAMERA, **cfg.get("camera", {})}, "jpeg": int(app.get("jpeg", 85)),
             "stats": stats, "labels": labels}
    return cv2.cvtColor(img, cv2.COLOR_RGB2BGR), truth


def write_jpeg(path, img: np.ndarray, quality: int) -> None:
    if not cv2.imwrite(str(path), img, [cv2.IMWRITE_JPEG_QUALITY, int(quality)]):
        raise OSError(f"cannot write {path}")


def write_camera(path, camera: dict | None = None) -> None:
    """The camera file (pixels; no distortion) of a config's ``camera`` dict, for ``correct --camera``."""
    c = {**DEFAULT_CAMERA, **(camera or {})}
    cam = {"fx": c["fx"], "fy": c["fy"], "cx": c["cx"], "cy": c["cy"],
           "k1": 0.0, "k2": 0.0, "p1": 0.0, "p2": 0.0, "k3": 0.0,
           "width": int(c["W"]), "height": int(c["H"])}
    with open(path, "w") as f:
        json.dump(cam, f)


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.split("\n\n")[0] + "\n\nusage: render_photo.py CONFIG.json OUT.jpg", file=sys.stderr)
        return 2
    with open(argv[0]) as f:
        cfg = json.load(f)
    img, truth = render_scene(cfg)
    write_jpeg(argv[1], img, truth["jpeg"])
    stem = argv[1].rsplit(".", 1)[0]
    write_camera(stem + ".camera.json", cfg.get("camera"))
    truth = {k: v for k, v in truth.items() if k != "labels"}
    with open(stem + ".truth.json", "w") as f:
        json.dump(truth, f, indent=1)
    print(json.dumps(truth["stats"]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
