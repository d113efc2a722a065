"""What the ship's camera sees: the horizon and first-over-water rules on constructed
charts (a bay, a peninsula, a far coast), and the panorama's JSON pixels."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely

from shoreviz.cameras.mirror import MirrorCamera
from shoreviz.errors import InputError
from shoreviz.geo.frames import LocalFrame
from shoreviz.ship.render import render_mercator, render_panorama
from shoreviz.ship.scene import (
    Occluders,
    PanoramaParams,
    chart_scene,
    horizon_distance_m,
    panorama,
)
from shoreviz.ship.state import ShipState

LAT0, LON0 = 47.28, -122.45
CAM = MirrorCamera(0.0281, 0.0234, 2252.0, 1600, 1600)
ORIGIN = LocalFrame(LAT0, LON0, 0.0)


def _lonlat(xy):
    xy = np.asarray(xy, dtype=float)
    lat, lon, _ = ORIGIN.geodetic_from_enu(np.column_stack([xy, np.zeros(len(xy))]))
    return np.column_stack([lon, lat])


def write_chart(path, polygons_xy):
    """A GeoJSON chart of land polygons given in local metres about (LAT0, LON0)."""
    feats = []
    for p in polygons_xy:
        ring = _lonlat(np.asarray(p.exterior.coords)).tolist()
        feats.append({"type": "Feature", "properties": {},
                      "geometry": {"type": "Polygon", "coordinates": [ring]}})
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return path


def _islet(y):  # a tiny islet far off so the chart's extent covers the ship
    return shapely.box(-2, y - 2, 2, y + 2)


def _scene(chart, ship_xy, height_m=15.0, **kw):
    lonlat = _lonlat([ship_xy])[0]
    state = ShipState(float(lonlat[1]), float(lonlat[0]), height_m, 0.0)
    return chart_scene(chart, state, CAM, PanoramaParams(shore_height_m=0.0, **kw))


def _visible_near(scene, xy, radius=5.0):
    """Visibility flags of the chart points within ``radius`` m of a place given in ORIGIN metres."""
    f = scene.frame
    out = []
    for ln in scene.lines:
        enu = ORIGIN.enu_from_geodetic(ln.lonlat[:, 1], ln.lonlat[:, 0], 0.0)
        near = np.hypot(enu[:, 0] - xy[0], enu[:, 1] - xy[1]) < radius
        out.extend(ln.visible[near].tolist())
    assert f is not None and out, f"no chart point near {xy}"
    return np.array(out)


def test_bay(tmp_path):
    land = shapely.box(-2000, -500, 2000, 3000).difference(shapely.box(-500, -600, 500, 1500))
    chart = write_chart(tmp_path / "bay.geojson", [land, _islet(-6000)])
    sc = _scene(chart, (0.0, -1000.0))
    assert _visible_near(sc, (0, 1500)).all()  # the far shore of the bay
    assert _visible_near(sc, (300, 1500)).all()
    assert _visible_near(sc, (-500, 800)).all()  # the bay's inner side walls
    assert _visible_near(sc, (1200, -500)).all()  # the coast facing the ship
    assert not _visible_near(sc, (0, 3000)).any()  # the coast behind the land
    assert not _visible_near(sc, (2000, 1000)).any()  # the side coasts, behind
    assert not _visible_near(sc, (-2000, 0)).any()


def test_peninsula(tmp_path):
    peninsula = shapely.box(-100, 0, 100, 1000)
    coast = shapely.box(-3000, 2000, 3000, 2500)
    chart = write_chart(tmp_path / "peninsula.geojson", [peninsula, coast, _islet(-6000)])
    sc = _scene(chart, (0.0, -500.0))
    # the peninsula's shadow on the coast behind it: |x| < 100 * 2500 / 500 = 500 m
    for x in (-400, -200, 0, 250, 450):
        assert not _visible_near(sc, (x, 2000)).any(), x
    for x in (-2000, -700, 600, 1500):
        assert _visible_near(sc, (x, 2000)).all(), x
    assert _visible_near(sc, (0, 0)).all()  # the peninsula's tip faces the ship
    assert not _visible_near(sc, (0, 1000)).any()  # its far end is behind it
    assert not _visible_near(sc, (0, 2500)).any()  # the coast's far side
    # the pixels: the seen part of the coast lies in the image, the hidden part is absent
    pano = panorama(sc, CAM)
    assert pano.polylines and all(np.isfinite(uv).all() for _, _, uv in pano.polylines)


def test_horizon(tmp_path):
    far = 16000.0  # beyond the 13.8 km horizon of a camera 15 m up, within that of 25 m (17.9 km)
    coast = shapely.box(-3000, far, 3000, far + 500)
    chart = write_chart(tmp_path / "far.geojson", [coast, _islet(-200)])
    assert horizon_distance_m(15.0, LAT0) == pytest.approx(13830, rel=0.01)
    low = _scene(chart, (0.0, 0.0), height_m=15.0, reach_m=5000.0)  # read the far coast too
    assert not _visible_near(low, (0, far), 40.0).any()
    assert all(ln.beyond_horizon[np.hypot(ln.enu_m[:, 0], ln.enu_m[:, 1]) > 15000].all() for ln in low.lines)
    high = _scene(chart, (0.0, 0.0), height_m=25.0)
    assert _visible_near(high, (0, far), 40.0).all()
    # refraction k = 0.13 lifts the horizon of 15 m to 14.8 km: still hidden; of 19 m to 16.7 km: seen
    assert not _visible_near(_scene(chart, (0.0, 0.0), height_m=19.0, reach_m=5000.0), (0, far), 40.0).any()
    assert _visible_near(_scene(chart, (0.0, 0.0), height_m=19.0, refraction_k=0.13), (0, far), 40.0).all()
    # the curvature: the visible far coast lies below the local level by about d^2 / 2R
    pts = high.points().enu_m
    d = np.hypot(pts[:, 0], pts[:, 1])
    i = np.argmax(d)
    assert pts[i, 2] == pytest.approx(-25.0 - d[i] ** 2 / (2 * 6.37e6), abs=1.0)


def test_first_hit_matches_shapely():
    land = [shapely.Polygon([(300, 200), (900, 400), (700, 1200), (250, 900)]), shapely.box(-800, -900, -300, 600)]
    occ = Occluders(land)
    union = shapely.union_all(land)
    for b in np.radians([10.0, 25.0, 33.3, 250.0, 290.0, 120.0]):
        ray = shapely.LineString([(0, 0), (5000 * math.sin(b), 5000 * math.cos(b))])
        hit = shapely.intersection(ray, union.boundary)
        want = shapely.distance(shapely.Point(0, 0), hit) if not hit.is_empty else np.inf
        got = occ.first_hit_m(np.array([b]))[0]
        assert got == pytest.approx(want, abs=1e-6) if np.isfinite(want) else np.isinf(got)


def test_json_pixels_reproject(tmp_path):
    land = shapely.box(-2000, -500, 2000, 3000).difference(shapely.box(-500, -600, 500, 1500))
    chart = write_chart(tmp_path / "bay.geojson", [land, _islet(-6000)])
    lonlat = _lonlat([(120.0, -900.0)])[0]
    state = ShipState(float(lonlat[1]), float(lonlat[0]), 18.0, 37.0, pitch_deg=1.0, roll_deg=-2.0)
    sc = chart_scene(chart, state, CAM, PanoramaParams(shore_height_m=0.0))
    data = json.loads(json.dumps(panorama(sc, CAM).as_dict()))
    assert data["xi"] == pytest.approx(CAM.xi) and data["gamma"] == pytest.approx(CAM.gamma_px)
    frame = LocalFrame(state.lat_deg, state.lon_deg, state.height_m)
    rot = state.rotation()[None]
    n = 0
    for line in data["lines"]:
        ll = np.asarray(line["lonlat"])
        uv = np.asarray(line["uv"])
        enu = frame.enu_from_geodetic(ll[:, 1], ll[:, 0], 0.0)
        u, v = CAM.project(enu, rot)
        assert np.abs(u[0] - uv[:, 0]).max() < 2e-3 and np.abs(v[0] - uv[:, 1]).max() < 2e-3
        n += len(ll)
    assert n > 100
    assert render_panorama(panorama(sc, CAM)).shape == (1600, 1600, 3)
    assert render_mercator(sc, 400).shape == (400, 400, 3)


def test_on_land_and_low_camera(tmp_path):
    chart = write_chart(tmp_path / "bay.geojson", [shapely.box(-2000, -500, 2000, 3000), _islet(-6000)])
    with pytest.raises(InputError, match="on land"):
        _scene(chart, (0.0, 1000.0))
    with pytest.raises(InputError, match="not above the water"):
        _scene(chart, (0.0, -1000.0), height_m=0.2)


def _with_pier(scene, x0, x1, y):
    """The scene plus a line-charted pier (SLCONS, visible, pier half width uncertainty) from (x0, y) to (x1, y)."""
    import dataclasses

    from shoreviz.ship.scene import ChartLine

    xy = np.column_stack([np.linspace(x0, x1, 200), np.full(200, float(y))])
    lonlat = _lonlat(xy)
    enu = scene.frame.enu_from_geodetic(lonlat[:, 1], lonlat[:, 0], 0.0)
    n = len(enu)
    pier = ChartLine("SLCONS", lonlat, enu, np.ones(n, bool), np.zeros(n, bool), scene.params.pier_half_width_m)
    return dataclasses.replace(scene, lines=(*scene.lines, pier))


def test_structure_in_front(tmp_path):
    from shoreviz.ship.scene import structure_in_front, structure_in_front_px

    coast = shapely.box(-3000, 1500, 3000, 2000)
    chart = write_chart(tmp_path / "coast.geojson", [coast, _islet(-6000)])
    sc = _scene(chart, (0.0, 0.0), height_m=19.0)
    near = _with_pier(sc, -200.0, 200.0, 1400.0)  # 100 m in front of the coast: merges with it in the image
    far = _with_pier(sc, -200.0, 200.0, 500.0)  # 1 km in front: a band of its own
    pts = near.points().enu_m
    coast_pt = np.abs(pts[:, 1] - 1500.0) < 2.0  # the ship is at ORIGIN
    behind = coast_pt & (np.abs(pts[:, 0]) < 150.0)
    aside = coast_pt & (np.abs(pts[:, 0]) > 400.0)
    sep = structure_in_front_px(near, CAM)
    assert behind.sum() > 10 and aside.sum() > 10
    assert np.isfinite(sep[behind]).all() and np.isinf(sep[aside]).all()
    # against the camera model: the radial pixel distance between the coast point and the pier's near side
    i = int(np.flatnonzero(behind)[0])
    b = math.atan2(pts[i, 0], pts[i, 1])
    d_near = (1400.0 - near.params.pier_half_width_m) / math.cos(b)
    q = near.frame.enu_from_geodetic(*ORIGIN.geodetic_from_enu(
        np.array([[d_near * math.sin(b), d_near * math.cos(b), 0.0]]))[:2], 0.0)
    u, v = CAM.project(np.vstack([pts[i], q.reshape(3)]), near.state.rotation()[None])
    r = np.hypot(u[0] - CAM.centre_px[0], v[0] - CAM.centre_px[1])
    assert sep[i] == pytest.approx(r[1] - r[0], rel=0.05)
    assert 0.5 < sep[i] < 3.0  # within a few pixels: the pier's edge can pass for the coast's
    d_front = structure_in_front(near, CAM)[1]
    assert d_front[i] == pytest.approx(d_near, abs=0.5)  # the pier's near side on the point's bearing
    assert np.isinf(d_front[aside]).all()
    sep_far = structure_in_front_px(far, CAM)
    pts_far = far.points().enu_m
    behind_far = (np.abs(pts_far[:, 1] - 1500.0) < 2.0) & (np.abs(pts_far[:, 0]) < 50.0)
    assert (sep_far[behind_far] > 10.0).all()  # 1 km in front: well apart in the image
    assert np.isinf(structure_in_front_px(sc, CAM)).all()  # no pier, nothing in front
