"""shoreviz ortho: pixel maps against the camera model, the chart line's offset, the command, orthority's orthophoto."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import in_ci
from typer.testing import CliRunner

from shoreviz.cameras.frame import FC6310R, FrameCamera
from shoreviz.cli import app
from shoreviz.export.grid import grid_crs, utm_crs
from shoreviz.export.ortho import OrthoGrid, choose_grid, ground_shift_m, pixel_maps
from shoreviz.geo.frames import LocalFrame, camera_from_enu

# FC6310R at a quarter of its size (the same lens), so that a photo renders in a second
SMALL = FrameCamera(1368, 912, 917.5, 915.8625, -0.7225, -0.22, FC6310R.k1, FC6310R.k2, FC6310R.p1, FC6310R.p2,
                    FC6310R.k3)
SITE = (54.5336, 18.5468)


def test_pixel_maps_equal_the_camera_model_between_the_lattice_nodes():
    from pyproj import Transformer

    frame = LocalFrame(SITE[0], SITE[1], 129.27)
    ang = (40.0, 3.0, -2.0)
    g = grid_crs(utm_crs(*SITE))
    og = choose_grid(SMALL, frame, [ang], 29.27, g)
    mu, mv = pixel_maps(SMALL, frame, ang, 29.27, og)
    rng = np.random.default_rng(0)
    cols = rng.integers(0, og.width_px, 4000)
    rows = rng.integers(0, og.height_px, 4000)
    x, y = og.xy_of(cols, rows)
    lon, lat, _ = Transformer.from_crs(g.horizontal.to_3d(), "EPSG:4979", always_xy=True).transform(
        x, y, np.full(len(x), 29.27))
    u, v = SMALL.project(frame.enu_from_geodetic(lat, lon, np.full(len(x), 29.27)), camera_from_enu(*ang)[None])
    inside = SMALL.in_frame(u[0], v[0], margin_px=-2)
    assert inside.sum() > 1000
    err = np.hypot(mu[rows, cols] - u[0], mv[rows, cols] - v[0])[inside]
    assert np.max(err) < 0.1, np.max(err)


def test_ground_resolution_is_the_photos():
    frame = LocalFrame(SITE[0], SITE[1], 129.27)
    og = choose_grid(FC6310R, frame, [(0.0, 0.0, 0.0)], 29.27, grid_crs(utm_crs(*SITE)))
    # 2.7 cm at 100 m; a little coarser when the (lens-stretched) footprint's box exceeds twice the photo's pixels
    assert 100.0 / FC6310R.focal_px * 0.97 <= og.gsd_m <= 1.1 * 100.0 / FC6310R.focal_px
    assert og.width_px * og.height_px <= 2 * FC6310R.width_px * FC6310R.height_px


def test_chart_offset_before_is_metres_and_zero_after():
    frame = LocalFrame(SITE[0], SITE[1], 129.27)
    pts = np.array([[x, y, -100.0] for x in np.linspace(-30, 30, 7) for y in np.linspace(-20, 20, 5)])
    after = (10.0, 0.0, 0.0)
    assert np.nanmax(ground_shift_m(FC6310R, frame, after, after, 29.27, pts)) < 1e-6
    d = ground_shift_m(FC6310R, frame, (10.0, 1.0, 0.0), after, 29.27, pts)
    assert np.nanmedian(d) == pytest.approx(100 * np.tan(np.radians(1.0)), rel=0.1)  # 1 deg at 100 m: 1.7 m


def _simulated(tmp_path, camera=SMALL, err=(1.5, -0.8, 0.6)):
    from shoreviz.synthetic.drone import (
        DEMO_GEOID_HEIGHT_M,
        Pose,
        RenderParams,
        demo_scene,
        simulate_photo,
        write_geojson,
    )

    scene, chart = demo_scene()
    write_geojson(tmp_path / "chart.geojson", chart)
    truth = Pose(SITE[0], SITE[1], DEMO_GEOID_HEIGHT_M + 100.0, 40.0, 2.0, -1.5)
    sp = simulate_photo(tmp_path / "photo.jpg", scene, truth, err, camera=camera, seed=3,
                        params=RenderParams(jpeg_quality=95))
    c = camera
    res = {"photo": str(tmp_path / "photo.jpg"), "chart": str(tmp_path / "chart.geojson"), "status": "ok",
           "initial": dict(zip(("yaw_deg", "pitch_deg", "roll_deg"), sp.reported.angles())),
           "corrected": dict(zip(("yaw_deg", "pitch_deg", "roll_deg"), truth.angles())),
           "std_deg": {"yaw_deg": 0.01, "pitch_deg": 0.01, "roll_deg": 0.01},
           "position": {"lat_deg": truth.lat_deg, "lon_deg": truth.lon_deg, "alt_m": truth.alt_m},
           "shore_height_m": scene.shore_height_m, "shoreline": {"features": None},
           "camera": {"width_px": c.width_px, "height_px": c.height_px, "fx_px": c.fx_px, "fy_px": c.fy_px,
                      "cx_px": c.cx_px, "cy_px": c.cy_px, "k1": c.k1, "k2": c.k2, "p1": c.p1, "p2": c.p2,
                      "k3": c.k3, "image_is_undistorted": False}}
    (tmp_path / "result.json").write_text(json.dumps(res))
    return tmp_path / "photo.jpg", tmp_path / "result.json", truth


def test_ortho_command_writes_both_geotiffs_the_png_and_the_recording(tmp_path):
    import rasterio

    photo, result, truth = _simulated(tmp_path)
    out = tmp_path / "o"
    r = CliRunner().invoke(app, ["ortho", str(photo), "--result", str(result), "--out", str(out)])
    assert r.exit_code == 0, r.output
    for f in ("ins.tif", "corrected.tif", "ortho.png", "ortho.json", "ortho.rrd"):
        assert (out / f).stat().st_size > 0, f
    with rasterio.open(out / "ins.tif") as a, rasterio.open(out / "corrected.tif") as b:
        assert a.crs.to_epsg() == 32634 and a.transform == b.transform and a.shape == b.shape and a.count == 3
        assert 0.1 < float(np.mean(b.read_masks(1) > 0)) < 1.0
    info = json.loads((out / "ortho.json").read_text())
    assert info["chart_offset_before_m"]["median"] > 1.0  # 1.5/0.8/0.6 deg of INS error at 100 m: metres
    from rerun.chunk import RrdReader

    paths = {str(c.entity_path) for c in RrdReader(out / "ortho.rrd").store().stream().to_chunks()}
    assert {"/ortho/before", "/ortho/after", "/ortho/before/chart", "/ortho/after/chart"} <= paths
    p = subprocess.run([sys.executable, "-m", "shoreviz", "ortho", str(photo), "--result", str(result), "--out",
                        str(out)], capture_output=True, text=True)
    assert p.returncode == 2 and "other files" in p.stderr and len(p.stderr.strip().splitlines()) == 1


def _ortho(photo, result, out, *more):
    return subprocess.run([sys.executable, "-m", "shoreviz", "ortho", str(photo), "--result", str(result), "--out",
                           str(out), "--no-recording", *map(str, more)], capture_output=True, text=True)


def test_a_truncated_photo_is_refused_as_correct_refuses_it(tmp_path):
    photo, result, _ = _simulated(tmp_path)
    data = photo.read_bytes()
    photo.write_bytes(data[: len(data) // 2])  # OpenCV decodes its first half and fills the rest with grey
    p = _ortho(photo, result, tmp_path / "o")
    assert p.returncode == 2, p.stdout + p.stderr
    assert "truncated JPEG" in p.stderr and str(photo) in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_a_photo_that_is_not_the_results_is_refused_unless_renamed_is_said(tmp_path):
    photo, result, _ = _simulated(tmp_path)
    other = tmp_path / "other.jpg"
    other.write_bytes(photo.read_bytes())
    p = _ortho(other, result, tmp_path / "o")
    assert p.returncode == 2 and "not the photo of" in p.stderr and "'photo.jpg'" in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()
    # the same name, other bytes: the result records the photo's size
    res = json.loads(result.read_text())
    res["photo_bytes"] = photo.stat().st_size + 1
    result.write_text(json.dumps(res))
    p = _ortho(photo, result, tmp_path / "o")
    assert p.returncode == 2 and "bytes" in p.stderr and "--photo-renamed" in p.stderr, p.stderr
    # the user says it is the photo (renamed, re-saved): it runs
    p = _ortho(other, result, tmp_path / "o", "--photo-renamed")
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "o" / "corrected.tif").is_file()


def _in_frame(angles, frame, lat, lon, h):
    """Geodetic-frame paper angles -> the same camera's angles in ``frame``."""
    from shoreviz.geo.frames import angles_from_camera_rotation, enu_from_ecef_rotation

    cam_from_ecef = camera_from_enu(*angles) @ enu_from_ecef_rotation(lat, lon, h)
    return angles_from_camera_rotation(cam_from_ecef @ enu_from_ecef_rotation(lat, lon, h, frame).T)


def test_a_geocentric_result_is_orthorectified_in_its_frame(tmp_path):
    from shoreviz.drone.ortho import make_ortho

    photo, result, truth = _simulated(tmp_path)
    res = json.loads(result.read_text())
    geo = make_ortho(photo, result, tmp_path / "geodetic", gsd_m=0.2)
    p = res["position"]
    for key in ("initial", "corrected"):  # the same cameras, their angles in the geocentric frame
        a = _in_frame(tuple(res[key][k] for k in ("yaw_deg", "pitch_deg", "roll_deg")), "geocentric",
                      p["lat_deg"], p["lon_deg"], p["alt_m"])
        res[key] = dict(zip(("yaw_deg", "pitch_deg", "roll_deg"), a))
    assert abs(res["corrected"]["pitch_deg"] - truth.pitch_deg) > 0.1  # 0.18 deg of lean at 54.5 N
    res["frame"] = "geocentric"
    gc_result = tmp_path / "geocentric.json"
    gc_result.write_text(json.dumps(res))
    gc = make_ortho(photo, gc_result, tmp_path / "geocentric", gsd_m=0.2, photo_renamed=True)
    g1, g2 = geo.grid, gc.grid  # both snapped to the resolution; the footprints' far edges differ a little
    assert g1.gsd_m == g2.gsd_m
    dc, dr = round((g2.west - g1.west) / g1.gsd_m), round((g1.north - g2.north) / g1.gsd_m)
    r0, c0 = max(0, dr), max(0, dc)
    r1, c1 = min(g1.height_px, dr + g2.height_px), min(g1.width_px, dc + g2.width_px)
    a, b = geo.after[r0:r1, c0:c1].astype(float), gc.after[r0 - dr:r1 - dr, c0 - dc:c1 - dc].astype(float)
    both = (a.sum(axis=2) > 0) & (b.sum(axis=2) > 0)
    assert both.mean() > 0.2
    diff = np.abs(a - b)[both]
    assert np.mean(diff) < 0.5, np.mean(diff)  # the same orthophoto (the geodetic frame's would be ~3 px off)
    res["frame"] = "ellipsoidal"
    gc_result.write_text(json.dumps(res))
    p = _ortho(photo, gc_result, tmp_path / "o", "--photo-renamed")
    assert p.returncode == 2 and "'ellipsoidal'" in p.stderr and str(gc_result) in p.stderr, p.stderr


@pytest.mark.slow
def test_orthority_orthorectifies_the_exported_photo_like_shoreviz(tmp_path):
    """``oty frame`` on the exported files (a flat DEM at the water plane) against shoreviz's own orthophoto."""
    try:
        import orthority  # noqa: F401
        import rasterio
    except ImportError:
        if in_ci():
            pytest.fail("orthority is not installed in CI", pytrace=False)
        pytest.skip("orthority not installed")
    import cv2
    from rasterio.transform import from_origin

    from shoreviz.export.ortho import orthophoto

    photo, result, truth = _simulated(tmp_path)
    r = CliRunner().invoke(app, ["export", str(result), "--format", "orthority", "--out", str(tmp_path / "exp")])
    assert r.exit_code == 0, r.output
    g = grid_crs(utm_crs(*SITE))
    frame = LocalFrame(truth.lat_deg, truth.lon_deg, truth.alt_m)
    og = choose_grid(SMALL, frame, [truth.angles()], 29.27, g)
    dem = tmp_path / "dem.tif"
    with rasterio.open(dem, "w", driver="GTiff", width=og.width_px // 10 + 20, height=og.height_px // 10 + 20,
                       count=1, dtype="float32", crs=g.horizontal.to_wkt(),
                       transform=from_origin(og.west - 10 * og.gsd_m * 10, og.north + 10 * og.gsd_m * 10,
                                             og.gsd_m * 10, og.gsd_m * 10)) as d:
        d.write(np.full((1, og.height_px // 10 + 20, og.width_px // 10 + 20), 29.27, dtype="float32"))
    oty = Path(sys.executable).parent / "oty"
    (tmp_path / "oty").mkdir()
    p = subprocess.run([str(oty), "frame", "-d", str(dem), "-ip", str(tmp_path / "exp" / "int_param.yaml"), "-ep",
                        str(tmp_path / "exp" / "ext_param.geojson"), "-r", str(og.gsd_m), "-i", "bilinear", "-fr",
                        "-od", str(tmp_path / "oty"), str(photo)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-2000:]
    tif = next((tmp_path / "oty").glob("*.tif"))
    with rasterio.open(tif) as src:
        theirs = src.read()
        mask = src.read_masks(1) > 0
        t = src.transform
        assert src.crs.to_epsg() == 32634
    # shoreviz's orthophoto on orthority's grid
    mine_grid = OrthoGrid(g, t.c, t.f, t.a, theirs.shape[2], theirs.shape[1])
    img = cv2.imread(str(photo))
    mine, ok = orthophoto(img, SMALL, frame, truth.angles(), 29.27, mine_grid)
    both = mask & ok
    assert both.mean() > 0.3
    a = cv2.cvtColor(np.ascontiguousarray(np.moveaxis(theirs, 0, 2)[:, :, ::-1]), cv2.COLOR_BGR2GRAY).astype(float)
    b = cv2.cvtColor(mine, cv2.COLOR_BGR2GRAY).astype(float)
    # the same geometry: the images agree pixel for pixel (a 1-pixel shift would leave edges of ~100 grey levels)
    assert np.median(np.abs(a - b)[both]) < 2.0
    shift = cv2.phaseCorrelate(np.where(both, a, 0).astype(np.float32), np.where(both, b, 0).astype(np.float32))[0]
    assert np.hypot(*shift) < 0.2
