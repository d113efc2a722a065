"""The independent renderers (benchmarks/independent/) against shoreviz's own projection.

The renderers must not import shoreviz (their independence is the point of the benchmark); this test
may. Each renders one small scene; the chart line that shoreviz projects at the truth must lie on
the rendered land/water boundary, and must not at a slightly or grossly wrong pose (the check can fail).
"""

import importlib.util
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import MD, need

ROOT = Path(__file__).resolve().parents[1]
INDEPENDENT = ROOT / "benchmarks" / "independent"
RENDERERS = ("render_panorama.py", "render_photo.py")


def _module(name: str):
    spec = importlib.util.spec_from_file_location(name, INDEPENDENT / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("name", RENDERERS)
def test_renderers_do_not_import_shoreviz(name):
    text = (INDEPENDENT / name).read_text()
    pattern = re.compile(r"^\s*from\s+shoreviz\b|^\s*import\s+[^#]*\bshoreviz\b|^\s*from\s+\."
                         r"|import_module\(\s*['\"]shoreviz|__import__\(\s*['\"]shoreviz")
    hits = [line for line in text.splitlines() if pattern.search(line)]
    assert not hits, f"{name} imports shoreviz: {hits}"


# --------------------------------------------------------------------------- panorama

def _panorama_uv(lat, lon, hcam, heading, focal, size, tmp_path):
    out = tmp_path / f"pan_{heading:.3f}.json"
    subprocess.run([sys.executable, "-m", "shoreviz", "panorama", "--chart", str(MD), "--lat", repr(lat),
                    "--lon", repr(lon), "--height", repr(hcam), "--heading", repr(heading), "--shore-height", "0",
                    "--mirror-a", "0.0281", "--mirror-b", "0.0234", "--focal-px", repr(focal),
                    "--size", f"{size},{size}", "--features", "LNDARE", "--json", str(out)],
                   check=True, capture_output=True, text=True)
    lines = json.loads(out.read_text())["lines"]
    uv = np.concatenate([np.array(line["uv"], float).reshape(-1, 2) for line in lines])
    ll = np.concatenate([np.array(line["lonlat"], float).reshape(-1, 2) for line in lines])
    ok = np.isfinite(uv).all(1)
    return uv[ok], ll[ok]


def _radial_match(rp, truth, uv):
    """Of the points with sea 1 px outward (nearer the ship), the share with land 1 px inward, and the
    median offset (px) of the land-to-sea transition along the radius from the point."""
    lab, ss = truth["labels"], truth["ss"]
    cam = rp.camera(truth["camera"])

    def at(p):
        i = np.floor((p[:, 1] + 0.5) * ss).astype(int)
        k = np.floor((p[:, 0] + 0.5) * ss).astype(int)
        inside = (i >= 0) & (i < lab.shape[0]) & (k >= 0) & (k < lab.shape[1])
        out = np.full(len(p), rp.LABEL_OUTSIDE)
        out[inside] = lab[i[inside], k[inside]]
        return out

    d = uv - np.array([cam.u0, cam.v0])
    n = d / np.linalg.norm(d, axis=1)[:, None]
    sel = at(uv + n) == rp.LABEL_SEA
    share = float((at(uv[sel] - n[sel]) == rp.LABEL_LAND).mean())
    offs = np.arange(-3.0, 3.01, 0.25)
    prof = np.stack([at(uv[sel] + o * n[sel]) for o in offs], 1) == rp.LABEL_LAND
    has = prof.any(1)
    last_land = offs[np.where(prof, np.arange(len(offs)), -1).max(1)[has]] + 0.125
    return share, float(np.median(last_land)), int(sel.sum())


def test_panorama_boundary_is_shoreviz_chart_line(tmp_path):
    need(MD)
    rp = _module("render_panorama")
    lat, lon, hcam, heading, focal, size = 38.975, -76.47, 15.0, 30.0, 1126.0, 800
    cfg = dict(chart=str(MD), lat=lat, lon=lon, hcam=hcam, heading=heading, appearance="crisp", seed=1,
               camera=dict(f=focal, W=size, H=size))
    img, truth = rp.render_scene(cfg)
    assert img.shape == (size, size, 3) and truth["labels"].shape == (2 * size, 2 * size)

    uv, ll = _panorama_uv(lat, lon, hcam, heading, focal, size, tmp_path)
    assert len(uv) > 500
    # 1. the renderer's own rays (the ones it renders with) through shoreviz's pixels point at the chart
    #    points: bearing (aeqd azimuth) and the water line's elevation on the Gaussian sphere
    cam = rp.camera(truth["camera"])
    X, Y, Z = cam.ray(uv[:, 0], uv[:, 1])
    a = math.radians(heading)
    east, north = X * math.cos(a) + Y * math.sin(a), -X * math.sin(a) + Y * math.cos(a)
    bear, elev = np.arctan2(east, north), np.arctan2(Z, np.hypot(east, north))
    from pyproj import Transformer

    tr = Transformer.from_crs("EPSG:4326", f"+proj=aeqd +lat_0={lat} +lon_0={lon} +datum=WGS84 +units=m",
                              always_xy=True)
    x, y = tr.transform(ll[:, 0], ll[:, 1])
    dist, r_e = np.hypot(x, y), rp.gaussian_radius(lat)
    bear_t = np.arctan2(x, y)
    elev_t = np.arctan2(r_e * np.cos(dist / r_e) - (r_e + hcam), r_e * np.sin(dist / r_e))
    dbear = np.degrees((bear - bear_t + np.pi) % (2 * np.pi) - np.pi)
    delev = np.degrees(elev - elev_t)
    assert np.abs(dbear).max() < 0.005 and np.abs(delev).max() < 0.005, (np.abs(dbear).max(), np.abs(delev).max())

    # 2. in the rendered class map, the visible chart line is the land/water boundary
    share, offset, n = _radial_match(rp, truth, uv)
    assert n > 500 and share > 0.9 and abs(offset) <= 0.5, (n, share, offset)
    # ... and not with the heading's sign flipped
    uv_bad, _ = _panorama_uv(lat, lon, hcam, -heading, focal, size, tmp_path)
    share_bad, offset_bad, _ = _radial_match(rp, truth, uv_bad)
    assert share_bad < 0.5, (share_bad, offset_bad)


# --------------------------------------------------------------------------- photo

def _photo_on_boundary(truth, yaw, pitch, roll) -> tuple[float, int]:
    """Share of shoreviz's projected COALNE points (at the given angles) with both water and
    non-water pixel centres within 1 px."""
    from shoreviz.cameras.frame import FrameCamera
    from shoreviz.geo.frames import LocalFrame, camera_from_enu
    from shoreviz.geo.projection import densify, lines_to_enu
    from shoreviz.sources.chart import read_shoreline

    d = 0.01
    sl = read_shoreline(MD, features=["COALNE"],
                        bbox=(truth["lon"] - d, truth["lat"] - d, truth["lon"] + d, truth["lat"] + d))
    frame = LocalFrame(truth["lat"], truth["lon"], truth["alt"])
    pts = densify(lines_to_enu(list(sl.lines), frame, truth["shore_height"]), 0.1).enu_m
    c = truth["camera"]
    cam = FrameCamera(int(c["W"]), int(c["H"]), c["fx"], c["fy"], c["cx"], c["cy"])
    u, v = cam.project(pts, camera_from_enu(yaw, pitch, roll)[None])
    u, v = u[0], v[0]
    ok = np.isfinite(u) & (u > 2) & (u < c["W"] - 3) & (v > 2) & (v < c["H"] - 3)
    u, v = u[ok], v[ok]
    water = truth["labels"] == 0
    has_w = np.zeros(len(u), bool)
    has_l = np.zeros(len(u), bool)
    for du in (-1, 0, 1, 2):
        for dv in (-1, 0, 1, 2):
            pu, pv = np.floor(u).astype(int) + du, np.floor(v).astype(int) + dv
            near = np.hypot(pu - u, pv - v) <= 1.0
            w = water[pv, pu]
            has_w |= near & w
            has_l |= near & ~w
    return float((has_w & has_l).mean()), len(u)


def test_photo_boundary_is_shoreviz_chart_line():
    need(MD)
    rph = _module("render_photo")
    cfg = {"chart": str(MD), "lat": 38.95002721588663, "lon": -76.46500376945147, "agl": 104.28, "yaw": 169.91,
           "pitch": 28.37, "roll": -1.14, "seed": 6, "appearance": "normal",
           "camera": {"W": 800, "H": 600, "fx": 730.0, "fy": 730.0, "cx": 4.0, "cy": -3.0}}
    img, truth = rph.render_scene(cfg)
    assert img.shape == (600, 800, 3) and truth["labels"].shape == (600, 800)
    assert rph.LABEL_WATER == 0
    y, p, r = truth["yaw"], truth["pitch"], truth["roll"]
    share, n = _photo_on_boundary(truth, y, p, r)
    assert n > 500 and share > 0.97, (n, share)
    # the check can fail: a sign flip of yaw or roll, or 0.2 deg of yaw or pitch, moves the line off
    for bad in ((-y, p, r), (y, p, -r), (y + 0.2, p, r), (y, p + 0.2, r)):
        share_bad, _ = _photo_on_boundary(truth, *bad)
        assert share_bad < 0.5, (bad, share_bad)
