"""Independent renderer of panoramic mirror-camera images, for benchmarking ``shoreviz locate``.

Independence: this module does not import shoreviz, and must not (tests/test_independent_renderers.py
checks it). It was written by a reviewer from the user docs (docs/conventions.md, "Ship: panoramic
mirror camera": the head-up observer frame) and the design notes (section 7: the unified central
catadioptric model, eq. 21 and its inverse) only, so that its habits are not those of shoreviz's own
simulator (shoreviz/synthetic/panorama.py). Only numpy, cv2, pyproj, shapely and pyogrio.

What it models:

- camera: the unified model, xi = 2ac/(a^2+c^2), gamma = f b^2/(a^2+c^2), c = sqrt(a^2+b^2); the
  image centre at (W/2 + cx, H/2 + cy), the zenith at the centre, image up = the bow (heading), image
  right = starboard (not mirrored); the rim at min(W, H)/2; 2x supersampled, area-averaged.
- world: WGS84 in the ship's azimuthal-equidistant frame (pyproj aeqd: geodesic azimuth and
  distance); the water a sphere of the Gaussian radius at the ship's latitude, at ellipsoidal
  height 0 (assumption: the water line is at height 0, so ``locate`` gets ``--shore-height 0`` and
  ``--height`` = the camera's height above the water, ``hcam``).
- land: the chart's LNDARE polygons (and, unless ``structures`` is false, SLCONS polygons and lines
  buffered to ``pier_half_w``) as raised terrain up to 38 km; beyond the cell's coverage (M_COVR
  CATCOV = 1), land cut by the coverage border is extended outward 30 km (``extend``). Terrain height
  on a 10 m raster: ``bank_h`` at the water's edge rising with a smoothstep over ``land_L`` metres to
  ``land_h``, plus ``land_bumps`` of band-limited noise; structures ``struct_h``. The water line
  itself (each bearing's segment/ray crossing of the land outline) is at height 0, exactly.
- visibility: per bearing column (14400 columns), the first hit by running-max elevation along the
  bearing; the sea by the ray's intersection with the sphere; sky otherwise.
- appearance (APPEARANCES): sky gradient, sea with wave texture, Fresnel brightening and sun
  glitter, land green/brown texture with concrete where low, exponential haze with range,
  vignetting, Gaussian blur, Gaussian noise, JPEG quality. No ships, no camera mount, no mask.

``render_scene(cfg)`` returns the image (BGR uint8) and its truth (the pose, the camera, the
per-(supersampled-)pixel class map: LABEL_SKY / LABEL_SEA / LABEL_LAND / LABEL_OUTSIDE).

    python benchmarks/independent/render_panorama.py CONFIG.json OUT.jpg

CONFIG.json: {"chart": path, "lat", "lon", "hcam": m above the water, "heading": deg,
"appearance": a key of APPEARANCES, "app": {overrides of the appearance and terrain keys},
"seed", "camera": {"a", "b", "f", "W", "H", "cx", "cy"}}. Writes OUT.jpg and OUT.truth.json
(the truth without the class map).
"""

from __future__ import annotations

import json
import math
import sys

import cv2
import numpy as np
import pyogrio
import shapely
from pyproj import Transformer

A_WGS = 6378137.0
E2 = 0.00669437999014

LABEL_OUTSIDE, LABEL_SKY, LABEL_SEA, LABEL_LAND = 0, 1, 2, 3

# the reviewer's camera (the paper's mirror, 1600 x 1600)
DEFAULT_CAMERA = {"a": 0.0281, "b": 0.0234, "f": 2252.0, "W": 1600, "H": 1600, "cx": 0.0, "cy": 0.0}
# terrain defaults (the reviewer's CLI); the benchmark draws them per scene
TERRAIN = {"land_h": 25.0, "land_L": 250.0, "bank_h": 1.5, "land_bumps": 4.0, "struct_h": 1.8}

APPEARANCES = {
    "clear": dict(sky_horizon=(238, 230, 222), sky_zenith=(205, 150, 95), sea=(95, 80, 60), sea_fresnel=0.35,
                  wave_amp=0.12, glitter=1.0, land_green=(85, 150, 115), land_brown=(95, 140, 165),
                  land_tex=0.2, concrete=(160, 165, 170), haze_km=25.0, vignette=0.25, blur=0.7,
                  noise=3.0, jpeg=85, sun_az=135.0),
    # the reviewer's "sanity" appearance (its report calls it "crisp")
    "crisp": dict(sky_horizon=(240, 235, 230), sky_zenith=(210, 160, 110), sea=(70, 60, 50), sea_fresnel=0.1,
                  wave_amp=0.05, glitter=0.0, land_green=(110, 170, 150), land_brown=(120, 165, 175),
                  land_tex=0.08, concrete=(150, 160, 165), haze_km=40.0, vignette=0.1, blur=0.7,
                  noise=2.0, jpeg=85, sun_az=135.0),
    "hazy": dict(sky_horizon=(220, 218, 214), sky_zenith=(200, 175, 150), sea=(105, 95, 82), sea_fresnel=0.4,
                 wave_amp=0.12, glitter=0.3, land_green=(75, 130, 100), land_brown=(90, 125, 145),
                 land_tex=0.2, concrete=(150, 155, 160), haze_km=5.0, vignette=0.3, blur=1.5,
                 noise=4.0, jpeg=85, sun_az=200.0),
    "lowcon": dict(sky_horizon=(195, 190, 185), sky_zenith=(170, 150, 130), sea=(110, 104, 95), sea_fresnel=0.3,
                   wave_amp=0.15, glitter=0.6, land_green=(100, 135, 115), land_brown=(110, 130, 140),
                   land_tex=0.22, concrete=(140, 140, 140), haze_km=8.0, vignette=0.35, blur=1.0,
                   noise=6.0, jpeg=85, sun_az=60.0),
}

RMAX = 38000.0  # land beyond this range is left out (m)
RES = 10.0  # terrain raster cell (m)
RR = 36000.0  # terrain raster half-width (m)
NB = 14400  # bearing columns
SS = 2  # supersampling


def gaussian_radius(lat: float) -> float:
    s = math.sin(math.radians(lat))
    w = 1 - E2 * s * s
    m = A_WGS * (1 - E2) / w ** 1.5
    n = A_WGS / math.sqrt(w)
    return math.sqrt(m * n)


def read_layer(path, layer):
    meta, _idx, geom, fields = pyogrio.raw.read(path, layer=layer)
    g = shapely.from_wkb(geom)
    return g[~shapely.is_missing(g)], meta, fields


class Chart:
    """The LNDARE land, SLCONS polygons and lines, and M_COVR CATCOV = 1 coverage of one S-57 cell."""

    def __init__(self, path):
        land, _, _ = read_layer(path, "LNDARE")
        self.land = shapely.make_valid(shapely.union_all(land[shapely.get_type_id(land) >= 3]))
        sl, _, _ = read_layer(path, "SLCONS")
        self.sl_poly = shapely.union_all(sl[shapely.get_type_id(sl) >= 3])
        self.sl_line = sl[(shapely.get_type_id(sl) == 1) | (shapely.get_type_id(sl) == 5)]
        cov, meta, fields = read_layer(path, "M_COVR")
        cat = fields[list(meta["fields"]).index("CATCOV")]
        self.cov = shapely.union_all(cov[np.asarray(cat) == 1])


_CHARTS: dict[str, Chart] = {}


def chart(path) -> Chart:
    """The :class:`Chart` of ``path``, read once per process."""
    key = str(path)
    if key not in _CHARTS:
        _CHARTS[key] = Chart(key)
    return _CHARTS[key]


def to_local(geom, tr):
    return shapely.transform(geom, lambda xy: np.column_stack(tr.transform(xy[:, 0], xy[:, 1])))


class Camera:
    """The unified central catadioptric model of a hyperbolic mirror (a, b) and a camera of focal f (px)."""

    def __init__(self, a, b, f, W, H, cx=0.0, cy=0.0, rim=None):
        c = math.sqrt(a * a + b * b)
        self.xi = 2 * a * c / (a * a + c * c)
        self.gamma = f * b * b / (a * a + c * c)
        self.u0, self.v0 = W / 2 + cx, H / 2 + cy
        self.W, self.H = W, H
        self.rim = rim if rim is not None else min(W, H) / 2

    def ray(self, u, v):
        """Unit rays (X right, Y up in the image, Z to the zenith) of pixels (u, v)."""
        x = (u - self.u0) / self.gamma
        y = -(v - self.v0) / self.gamma
        m2 = x * x + y * y
        lam = (self.xi + np.sqrt(1 + (1 - self.xi ** 2) * m2)) / (m2 + 1)
        return lam * x, lam * y, lam - self.xi

    def project(self, X, Y, Z):
        n = np.sqrt(X * X + Y * Y + Z * Z)
        d = Z + self.xi * n
        return self.u0 + self.gamma * X / d, self.v0 - self.gamma * Y / d


def camera(cfg: dict | None = None) -> Camera:
    """The :class:`Camera` of a config's ``camera`` dict (missing keys: DEFAULT_CAMERA)."""
    c = {**DEFAULT_CAMERA, **(cfg or {})}
    return Camera(c["a"], c["b"], c["f"], int(c["W"]), int(c["H"]), c["cx"], c["cy"])


def bilinear(img, mx, my, wrap=False):
    h, w = img.shape
    if wrap:
        mx = np.mod(mx, w)
        my = np.mod(my, h)
    else:
        mx = np.clip(mx, 0, w - 1.001)
        my = np.clip(my, 0, h - 1.001)
    x0 = np.floor(mx).astype(np.int64)
    y0 = np.floor(my).astype(np.int64)
    fx = (mx - x0).astype(np.float32)
    fy = (my - y0).astype(np.float32)
    x1 = (x0 + 1) % w if wrap else x0 + 1
    y1 = (y0 + 1) % h if wrap else y0 + 1
    return ((img[y0, x0] * (1 - fx) + img[y0, x1] * fx) * (1 - fy)
            + (img[y1, x0] * (1 - fx) + img[y1, x1] * fx) * fy)


def value_noise(shape, rng, octaves=((8, 1.0), (32, 0.5), (128, 0.25))):
    """Periodic (seamless) band-limited noise, unit std."""
    h, w = shape
    fy = np.fft.fftfreq(h)[:, None]
    fx = np.fft.rfftfreq(w)[None, :]
    f = np.sqrt(fx * fx + fy * fy)
    filt = np.zeros_like(f)
    for cells, amp in octaves:
        f0 = cells / max(h, w)
        filt += amp * np.exp(-(f / f0) ** 2) / f0
    wn = rng.standard_normal(shape)
    out = np.fft.irfft2(np.fft.rfft2(wn) * filt, s=shape).astype(np.float32)
    return out / np.std(out)


def _fill_polygons(mask, g, val):
    for p in shapely.get_parts(g):
        if p.geom_type != "Polygon":
            continue
        ring = np.asarray(p.exterior.coords)
        pts = np.round(np.column_stack(((ring[:, 0] + RR) / RES - 0.5, (RR - ring[:, 1]) / RES - 0.5)))
        cv2.fillPoly(mask, [pts.astype(np.int32)], val)
        for hole in p.interiors:
            c_ = np.asarray(hole.coords)
            pts = np.round(np.column_stack(((c_[:, 0] + RR) / RES - 0.5, (RR - c_[:, 1]) / RES - 0.5)))
            cv2.fillPoly(mask, [pts.astype(np.int32)], 0)


def render(ch: Chart, lat, lon, hcam, heading, cam: Camera, app: dict, seed: int):
    """(image BGR uint8, class map on the SS-times supersampled grid, stats) of one scene.

    hcam: camera height above the water line (m). app: an appearance dict with the TERRAIN keys.
    """
    rng = np.random.default_rng(seed)
    R = gaussian_radius(lat)
    tr = Transformer.from_crs("EPSG:4326", f"+proj=aeqd +lat_0={lat} +lon_0={lon} +datum=WGS84 +units=m",
                              always_xy=True)
    disc = shapely.Point(0, 0).buffer(RMAX, 256)
    land = to_local(ch.land, tr)
    cov = to_local(shapely.segmentize(ch.cov, 0.0005), tr)
    # extension beyond coverage: coverage border parts that lie in land, extruded outward
    border_land = shapely.intersection(cov.boundary, land.buffer(0.5))
    ext = shapely.difference(shapely.buffer(border_land, 30000, cap_style="flat", join_style="round"), cov)
    if not app.get("extend", True):
        ext = shapely.Polygon()
    natural = shapely.intersection(shapely.union(land, ext), disc)
    structs = []
    if app.get("structures", True):
        structs = [to_local(ch.sl_poly, tr)]
        lines = to_local(shapely.union_all(ch.sl_line), tr)
        structs.append(shapely.buffer(lines, app.get("pier_half_w", 1.5), cap_style="flat"))
    solid = shapely.make_valid(shapely.union_all([natural] + structs))
    solid = shapely.intersection(solid, disc)
    if shapely.contains_xy(solid, 0.0, 0.0):
        raise ValueError("ship on land")

    # --- height raster (terrain rising inland) ---
    n = int(2 * RR / RES)
    mask = np.zeros((n, n), np.uint8)
    _fill_polygons(mask, natural, 1)
    dist = cv2.distanceTransform(mask, cv2.DIST_L2, 5) * RES
    hn = value_noise((n // 8, n // 8), rng)
    hn = cv2.resize(hn, (n, n), interpolation=cv2.INTER_LINEAR)
    h_max, length = app["land_h"], app["land_L"]
    ramp = np.clip(dist / length, 0, 1)
    ramp = ramp * ramp * (3 - 2 * ramp)
    hb = app["bank_h"]
    height = (hb + (h_max - hb) * ramp + ramp * app["land_bumps"] * hn).astype(np.float32)
    height[mask == 0] = app["struct_h"]
    del dist, hn, ramp

    def sample_h(x, y):
        return bilinear(height, (x + RR) / RES - 0.5, (RR - y) / RES - 0.5)

    # --- boundary segments of solid: their crossings with each bearing column ---
    rings = []
    for p in shapely.get_parts(solid):
        if p.geom_type != "Polygon":
            continue
        rings.append(np.asarray(p.exterior.coords))
        rings += [np.asarray(r_.coords) for r_ in p.interiors]
    P1 = np.concatenate([r_[:-1] for r_ in rings])
    P2 = np.concatenate([r_[1:] for r_ in rings])
    dB = 2 * np.pi / NB
    b1 = np.arctan2(P1[:, 0], P1[:, 1])
    b2 = np.arctan2(P2[:, 0], P2[:, 1])
    db = (b2 - b1 + np.pi) % (2 * np.pi) - np.pi
    lo = np.minimum(b1, b1 + db)
    hi = np.maximum(b1, b1 + db)
    k0 = np.ceil(lo / dB).astype(np.int64)
    k1 = np.floor(hi / dB).astype(np.int64)
    cnt = np.maximum(k1 - k0 + 1, 0)
    seg = np.repeat(np.arange(len(P1)), cnt)
    kk = np.repeat(k0, cnt) + (np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt))
    beta = kk * dB
    dx, dy = np.sin(beta), np.cos(beta)
    e = P2[seg] - P1[seg]
    p1 = P1[seg]
    den = dx * e[:, 1] - dy * e[:, 0]
    t = (p1[:, 0] * e[:, 1] - p1[:, 1] * e[:, 0]) / den
    col = kk % NB
    keep = np.isfinite(t) & (t > 0)
    col, t = col[keep], t[keep]
    order = np.lexsort((t, col))
    col, t = col[order], t[order]
    # parity intervals (land entered at an even crossing) per column
    start = np.searchsorted(col, np.arange(NB))
    end = np.searchsorted(col, np.arange(NB), side="right")
    rank = np.arange(len(col)) - start[col]
    enter = rank % 2 == 0
    a_idx = np.nonzero(enter)[0]
    has_b = a_idx + 1 < end[col[a_idx]]
    b_val = np.where(has_b, t[np.minimum(a_idx + 1, len(t) - 1)], RMAX)
    iv_c, iv_a, iv_b = col[a_idx], t[a_idx], b_val
    # --- land samples along each interval (the first at the water line, height 0) ---
    seglen = iv_b - iv_a
    step = np.clip(0.004 * iv_a, 2.0, 60.0)
    ns = np.ceil(seglen / step).astype(np.int64) + 1
    tot = ns + 1  # + waterline sample
    sc = np.repeat(iv_c, tot)
    loc = np.arange(tot.sum()) - np.repeat(np.cumsum(tot) - tot, tot)
    a_r = np.repeat(iv_a, tot)
    b_r = np.repeat(iv_b, tot)
    st_r = np.repeat(seglen / np.maximum(ns - 1, 1), tot)
    sd = np.where(loc == 0, a_r, np.minimum(a_r + 0.02 + (loc - 1) * st_r, b_r - 0.02))
    sd = np.maximum(sd, a_r)
    bet = sc * dB
    sx, sy = sd * np.sin(bet), sd * np.cos(bet)
    sh = sample_h(sx, sy)
    sh[loc == 0] = 0.0
    ang = sd / R
    horiz = (R + sh) * np.sin(ang)
    vert = (R + sh) * np.cos(ang) - (R + hcam)
    sel = np.arctan2(vert, horiz)
    G = np.maximum.accumulate(sel + 10.0 * sc)
    cend = np.searchsorted(sc, np.arange(NB), side="right")
    # crossing table for "is d inside land"
    Tc = t + 1e6 * col

    # --- pixel rays, supersampled ---
    W, H = cam.W, cam.H
    ii = (np.arange(W * SS) + 0.5) / SS - 0.5
    jj = (np.arange(H * SS) + 0.5) / SS - 0.5
    U, V = np.meshgrid(ii, jj)
    rr = np.hypot(U - cam.u0, V - cam.v0)
    inside = rr <= cam.rim + 1
    u, v = U[inside], V[inside]
    X, Y, Z = cam.ray(u, v)
    A = math.radians(heading)
    E_ = X * math.cos(A) + Y * math.sin(A)
    N_ = -X * math.sin(A) + Y * math.cos(A)
    bear = np.arctan2(E_, N_)
    elev = np.arctan2(Z, np.hypot(E_, N_))
    colp = np.round(bear / dB).astype(np.int64) % NB
    idx = np.searchsorted(G, elev + 10.0 * colp, side="left")
    land_hit = idx < cend[colp]
    idx_c = np.minimum(idx, len(sd) - 1)
    d_land = np.where(land_hit, sd[idx_c], np.inf)
    # sea
    RH = R + hcam
    se = np.sin(elev)
    disc_ = RH * RH * se * se - (2 * R * hcam + hcam * hcam)
    sea_ok = (se < 0) & (disc_ >= 0)
    tt = -RH * se - np.sqrt(np.maximum(disc_, 0))
    d_sea = np.where(sea_ok, R * np.arctan2(tt * np.cos(elev), RH + tt * se), np.inf)
    # d_sea inside a land interval? (parity of crossings before it)
    j = np.searchsorted(Tc, np.where(sea_ok, d_sea, 0) + 1e6 * colp)
    ncross = j - start[colp]
    sea_in_land = sea_ok & (ncross % 2 == 1)
    fix = sea_in_land & (d_land > d_sea)
    d_land = np.where(fix, d_sea, d_land)
    land_hit |= fix
    is_land = land_hit & (d_land <= d_sea)
    is_sea = sea_ok & ~is_land
    d = np.where(is_land, d_land, np.where(is_sea, d_sea, np.inf))
    gx, gy = d * np.sin(bear), d * np.cos(bear)

    # --- appearance ---
    def tex(x, y, scale, tsz=1024, seed_=0):
        T = value_noise((tsz, tsz), np.random.default_rng(seed + 1000 + seed_))
        return bilinear(T, x / scale, y / scale, wrap=True)

    col3 = np.zeros((u.size, 3), np.float32)
    sky_h = np.array(app["sky_horizon"], np.float32)
    sky_z = np.array(app["sky_zenith"], np.float32)
    el_deg = np.degrees(elev)
    w = np.clip(el_deg / 35.0, 0, 1) ** 0.6
    skyc = sky_h[None] * (1 - w[:, None]) + sky_z[None] * w[:, None]
    sun_az = app["sun_az"]
    dbs = np.degrees((bear - math.radians(sun_az) + np.pi) % (2 * np.pi) - np.pi)
    col3[:] = skyc
    # sea
    ms = is_sea
    gxs, gys = np.where(ms, gx, 0), np.where(ms, gy, 0)
    waves = tex(gxs[ms], gys[ms], 0.6, seed_=1) * 0.6 + tex(gxs[ms] * 0.3, gys[ms], 2.5, seed_=2) * 0.4
    sea_base = np.array(app["sea"], np.float32)
    dep = -el_deg[ms]
    fres = np.clip(1.0 - dep / 6.0, 0, 1) ** 2 * app["sea_fresnel"]
    seac = sea_base[None] * (1 + app["wave_amp"] * waves[:, None])
    seac = seac * (1 - fres[:, None]) + sky_h[None] * 0.8 * fres[:, None]
    glit_zone = np.exp(-(dbs[ms] / 12.0) ** 2) * np.exp(-((dep - 8) / 6.0) ** 2)
    spark = (tex(gxs[ms], gys[ms] * 1.7, 0.25, seed_=3) > 2.2) * glit_zone * app["glitter"]
    seac = seac + spark[:, None] * 160
    col3[ms] = seac
    # land
    ml = is_land
    gxl, gyl = gx[ml], gy[ml]
    t1 = tex(gxl, gyl, 3.0, seed_=4)
    t2 = tex(gxl, gyl, 25.0, seed_=5)
    green = np.array(app["land_green"], np.float32)
    brown = np.array(app["land_brown"], np.float32)
    mixw = np.clip(0.5 + 0.35 * t2, 0, 1)[:, None]
    landc = green[None] * mixw + brown[None] * (1 - mixw)
    landc = landc * (1 + app["land_tex"] * t1[:, None])
    # structures / bank slightly lighter (concrete) where terrain low
    hh = sample_h(gxl, gyl)
    conc = np.clip((app["bank_h"] + 0.8 - hh) / 0.8, 0, 1)[:, None] * 0.6
    landc = landc * (1 - conc) + np.array(app["concrete"], np.float32)[None] * conc
    col3[ml] = landc
    # haze
    hz = np.where(np.isfinite(d), 1 - np.exp(-d / app["haze_km"] / 1000.0), 0.0)[:, None]
    col3 = col3 * (1 - hz) + sky_h[None] * hz
    img = np.zeros((H * SS, W * SS, 3), np.float32)
    img[inside] = col3
    labels = np.full((H * SS, W * SS), LABEL_OUTSIDE, np.uint8)
    labels[inside] = np.where(is_land, LABEL_LAND, np.where(is_sea, LABEL_SEA, LABEL_SKY))
    img = cv2.resize(img, (W, H), interpolation=cv2.INTER_AREA)
    # vignetting, blur, rim, noise
    uu, vv = np.meshgrid(np.arange(W), np.arange(H))
    r1 = np.hypot(uu - cam.u0, vv - cam.v0)
    img *= (1 - app["vignette"] * (r1 / cam.rim) ** 2)[..., None]
    img[r1 > cam.rim] = 0
    img = cv2.GaussianBlur(img, (0, 0), app["blur"])
    img += rng.normal(0, app["noise"], img.shape).astype(np.float32)
    img[r1 > cam.rim] = 0
    img = np.clip(img, 0, 255).astype(np.uint8)
    stats = dict(frac_land=float(is_land.mean()), frac_sea=float(is_sea.mean()))
    return img, labels, stats


def appearance(cfg: dict) -> dict:
    """The appearance dict of a config: APPEARANCES[cfg["appearance"]], TERRAIN, then cfg["app"]."""
    return {**APPEARANCES[cfg.get("appearance", "clear")], **TERRAIN, **cfg.get("app", {})}


def render_scene(cfg: dict) -> tuple[np.ndarray, dict]:
    """(image BGR uint8, truth) of one scene config (see the module docstring).

    truth: the pose (lat, lon, hcam, heading; the water line at ellipsoidal height 0), the camera,
    ``jpeg`` (the appearance's quality), ``stats`` and ``labels``: the class map on the
    ``ss``-times supersampled grid (sub-pixel (i, j) is pixel ((j + 0.5)/ss - 0.5, (i + 0.5)/ss - 0.5)).
    """
    app = appearance(cfg)
    cam_cfg = {**DEFAULT_CAMERA, **cfg.get("camera", {})}
    img, labels, stats = render(chart(cfg["chart"]), cfg["lat"], cfg["lon"], cfg["hcam"], cfg["heading"],
                                camera(cam_cfg), app, int(cfg.get("seed", 0)))
    truth = {"chart": str(cfg["chart"]), "lat": cfg["lat"], "lon": cfg["lon"], "hcam": cfg["hcam"],
             "heading": cfg["heading"], "shore_height": 0.0, "camera": cam_cfg, "jpeg": int(app["jpeg"]),
             "stats": stats, "ss": SS, "labels": labels}
    return img, truth


def write_jpeg(path, img: np.ndarray, quality: int) -> None:
    if not cv2.imwrite(str(path), img, [cv2.IMWRITE_JPEG_QUALITY, int(quality)]):
        raise OSError(f"cannot write {path}")


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.split("\n\n")[0] + "\n\nusage: render_panorama.py CONFIG.json OUT.jpg", file=sys.stderr)
        return 2
    with open(argv[0]) as f:
        cfg = json.load(f)
    img, truth = render_scene(cfg)
    write_jpeg(argv[1], img, truth["jpeg"])
    truth = {k: v for k, v in truth.items() if k != "labels"}
    with open(argv[1].rsplit(".", 1)[0] + ".truth.json", "w") as f:
        json.dump(truth, f, indent=1)
    print(json.dumps(truth["stats"]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
