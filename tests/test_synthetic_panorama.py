"""The panorama simulator measured against physics: its rendered water line lies where eq. 21
projects the chart line (no anti-aliasing bias), and its files."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import shapely
from conftest import need, one_line_error, run_here

from shoreviz.geo.frames import LocalFrame
from shoreviz.ship.scene import PanoramaParams, chart_scene
from shoreviz.ship.state import ShipState
from shoreviz.synthetic.drone import write_geojson
from shoreviz.synthetic.panorama import (
    DEMO_CAMERA,
    PanoRenderParams,
    render_panorama_image,
    simulate_panorama,
    write_demo_chart,
)


def edge_offsets(tmp_path, heading=33.0, height=14.0):
    """Radial offset (px) of the rendered water/land edge from the projected chart line at each
    visible chart point where the line runs across the radius (land inside, water outside)."""
    chart, origin = write_demo_chart(tmp_path / "bay.geojson")
    truth = ShipState(origin[0], origin[1], height, heading)
    img, _ = render_panorama_image(chart, truth, DEMO_CAMERA, 0.0, PanoRenderParams(), noise_free=True)
    grey = img[..., 0].astype(np.float32)
    scene = chart_scene(chart, truth, DEMO_CAMERA, PanoramaParams(shore_height_m=0.0))
    pts = scene.points()
    u, v = DEMO_CAMERA.project(pts.enu_m, truth.rotation()[None])
    u, v = u[0].astype(float), v[0].astype(float)
    u0, v0 = DEMO_CAMERA.centre_px
    r = np.hypot(u - u0, v - v0)
    du, dv = (u - u0) / r, (v - v0) / r
    # the line's direction in the image: keep points where it runs within 15 deg of tangential
    tu = np.gradient(u)
    tv = np.gradient(v)
    same = np.concatenate([[False], pts.line_id[1:] == pts.line_id[:-1]]) & np.concatenate(
        [pts.line_id[:-1] == pts.line_id[1:], [False]])
    cosang = np.abs(tu * du + tv * dv) / np.maximum(np.hypot(tu, tv), 1e-9)
    keep = same & (cosang < np.sin(np.radians(15))) & DEMO_CAMERA.in_frame(u, v)
    offs = []
    t = np.arange(-4.0, 4.01, 0.05)
    for i in np.flatnonzero(keep)[::5]:
        su = (u[i] + t * du[i]).astype(np.float32)
        sv = (v[i] + t * dv[i]).astype(np.float32)
        prof = cv2.remap(grey, su[None], sv[None], cv2.INTER_LINEAR)[0]
        inner, outer = prof[0], prof[-1]
        if not (inner > 150 and outer < 80):  # land inside, water outside: a clean water line
            continue
        half = 0.5 * (inner + outer)
        k = np.flatnonzero((prof[:-1] >= half) & (prof[1:] < half))
        if len(k) != 1:
            continue
        k = k[0]
        offs.append(t[k] + (prof[k] - half) / (prof[k] - prof[k + 1]) * (t[k + 1] - t[k]))
    return np.asarray(offs)


def test_water_line_where_the_chart_projects(tmp_path):
    offs = edge_offsets(tmp_path)
    assert len(offs) > 200
    # measured on the demo bay: mean and std of the rendered edge minus the projected line
    print(f"water line offset: mean {offs.mean():+.3f} px, std {offs.std():.3f} px, n {len(offs)}")
    assert abs(offs.mean()) < 0.1
    assert offs.std() < 0.35


def test_simulate_files(tmp_path):
    chart, origin = write_demo_chart(tmp_path / "bay.geojson")
    truth = ShipState(origin[0], origin[1], 15.0, 10.0)
    sim = simulate_panorama(tmp_path / "p.jpg", chart, truth, 0.0, DEMO_CAMERA, heading_error_deg=1.5,
                            position_error_m=(5.0, -3.0), seed=1)
    img = cv2.imread(sim.image)
    assert img.shape == (DEMO_CAMERA.height_px, DEMO_CAMERA.width_px, 3)
    assert img[0, 0].max() < 10  # outside the mirror rim: black
    d = json.loads((tmp_path / "p.truth.json").read_text())
    assert d["truth"]["heading_deg"] == pytest.approx(10.0)
    assert d["reported"]["heading_deg"] == pytest.approx(11.5)
    mask = cv2.imread(d["mask"], cv2.IMREAD_GRAYSCALE)
    assert mask.shape == img.shape[:2] and (mask > 0).mean() > 0.01


def test_land_beyond_six_km_but_within_the_horizon_is_drawn(tmp_path):
    """An island 9 km north of a camera 15 m up (horizon 13.8 km) stands over the water line
    the chart side sees; the renderer once read only 6 km of chart around the ship."""
    origin = (47.3, -122.5)
    frame = LocalFrame(origin[0], origin[1], 0.0)
    def land(x0, y0, x1, y1):
        ring = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
        lat, lon, _ = frame.geodetic_from_enu(np.column_stack([ring, np.zeros(4)]))
        return shapely.Polygon(np.column_stack([lon, lat])), {"name": "land"}

    chart = tmp_path / "island.geojson"  # the island, and a shore 2 km south (the chart's extent holds the ship)
    write_geojson(chart, [land(-400.0, 8800.0, 400.0, 9600.0), land(-400.0, -2400.0, 400.0, -2000.0)])
    truth = ShipState(origin[0], origin[1], 15.0, 0.0)
    img, _ = render_panorama_image(chart, truth, DEMO_CAMERA, 0.0, PanoRenderParams(), noise_free=True)
    scene = chart_scene(chart, truth, DEMO_CAMERA, PanoramaParams(shore_height_m=0.0))
    assert scene.n_visible > 0  # the chart side sees the island's shore
    # straight ahead (north), a tenth of a degree over the water line: the island's wall, not the sky
    el = np.radians(-0.05)  # the shore 9 km off lies 0.14 deg below the level, the 35 m wall's top 0.09 above it
    d = np.array([[0.0, np.cos(el), np.sin(el)]])
    u, v = DEMO_CAMERA.project(d, truth.rotation()[None])
    level = float(img[int(round(float(v[0, 0]))), int(round(float(u[0, 0]))), 0])
    assert 150 < level < 200, level  # the noise-free land level (175), not the sky (225) or the water (60)


# --------------------------------------------------------------------------- the command line's bad input


def test_simulate_panorama_refuses_to_write_over_its_chart(tmp_path, capsys, monkeypatch):
    """OUT, OUT.truth.json, OUT.mask.png naming the chart: refused (exit 2), the chart untouched (OUT was once
    written over the chart, exit 0)."""
    from conftest import MD

    src = need(MD).read_bytes()
    for name, out in (("chart.jpg", "chart.jpg"), ("p.truth.json", "p.jpg"), ("p.mask.png", "p.jpg")):
        chart = tmp_path / name
        chart.write_bytes(src)
        code, _, err = run_here(capsys, monkeypatch, "simulate-panorama", tmp_path / out, "--chart", chart,
                                 "--lat", "38.975", "--lon", "-76.47")
        one_line_error(code, err, "names the chart given as input")
        assert chart.read_bytes() == src
        chart.unlink()
    assert not [p for p in tmp_path.iterdir()]


def test_simulate_panorama_bad_values_are_one_line(tmp_path, capsys, monkeypatch):
    """Each refused before anything is written (exit 2, one line naming the option or the problem)."""
    from conftest import MD

    chart = need(MD)
    at = ["--chart", chart, "--lat", "38.975", "--lon", "-76.47"]
    out = tmp_path / "p.jpg"
    cases = [
        (at + ["--seed", "-1"], "--seed"),
        (at + ["--height", "-5"], "--height"),
        (at + ["--height", "0"], "--height"),
        (["--chart", chart, "--lat", "38.978", "--lon", "-76.492"], "on land"),
        (["--chart", chart, "--lat", "47.28", "--lon", "-122.44"], "outside the chart"),
        (at + ["--size", "20000,20000"], "--size"),
        (at + ["--position-error", "nan,3"], "--position-error"),
        (at + ["--inner-px", "-10"], "--inner-px"),
        (["--size", "20000,20000"], "--size"),  # the demo bay: its chart not written either
    ]
    for args, word in cases:
        code, _, err = run_here(capsys, monkeypatch, "simulate-panorama", out, *args)
        one_line_error(code, err, word)
        assert not list(tmp_path.iterdir()), (args, list(tmp_path.iterdir()))
    for name in ("p.png", "p.txt"):  # JPEG bytes under another format's name: refused
        code, _, err = run_here(capsys, monkeypatch, "simulate-panorama", tmp_path / name, *at)
        one_line_error(code, err, ".jpg")
    assert not list(tmp_path.iterdir())


def test_simulate_panorama_demo_bay_files_and_truth(tmp_path, monkeypatch, capsys):
    """Without --chart: OUT, its truth, mask and the demo bay's chart; the truth's paths absolute (the run is
    made from another folder), its heights named for what they are."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    code, _, err = run_here(capsys, monkeypatch, "simulate-panorama", "sub/p.jpg", "--height", "12",
                             "--shore-height", "3", "--no-clutter")
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["p.chart.geojson", "p.jpg", "p.mask.png",
                                                                    "p.truth.json"]
    d = json.loads((tmp_path / "sub" / "p.truth.json").read_text())
    for key in ("image", "mask", "chart"):
        assert Path(d[key]).is_absolute() and Path(d[key]).is_file(), d[key]
    assert Path(d["chart"]) == tmp_path / "sub" / "p.chart.geojson"
    assert d["truth"]["ellipsoidal_height_m"] == pytest.approx(15.0)
    assert d["truth"]["height_above_water_m"] == pytest.approx(12.0)
    assert "height_m" not in d["truth"]
