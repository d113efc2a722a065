"""shoreviz export: the grid at each camera, the formats against their consumers (orthority reads them), bad input."""

import csv
import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest
from conftest import in_ci
from pyproj import CRS, Proj, Transformer
from typer.testing import CliRunner

from shoreviz.cameras.frame import FC6310R, FrameCamera
from shoreviz.cli import app
from shoreviz.errors import InputError
from shoreviz.export.formats import (
    PhotoRecord,
    export,
    opk_from_rotation,
    rotation_from_opk,
    world_from_patb,
)
from shoreviz.export.grid import grid_crs, grid_frames
from shoreviz.geo.frames import LocalFrame, camera_from_enu


def orthority_or_skip():
    try:
        import orthority  # noqa: F401
    except ImportError:
        if in_ci():
            pytest.fail("orthority is not installed in CI (.ci/run installs it with --no-deps)", pytrace=False)
        pytest.skip("orthority not installed (pip install --no-deps orthority)")


# Sydney, 0.5 deg east of UTM 56's central meridian (k ~ 0.9996, convergence ~ -0.28 deg)
SITE = (-33.85, 153.5)
POSES = [  # lat, lon, h, (yaw, pitch, roll), plane height
    (SITE[0], SITE[1], 140.0, (37.0, 6.0, -3.0), 22.0),
    (SITE[0] + 0.001, SITE[1] - 0.002, 121.0, (-150.0, 1.0, 2.0), 22.0),
    (SITE[0] - 0.002, SITE[1] + 0.001, 180.0, (95.0, -12.0, 0.5), 22.0),
]


def _records(camera=FC6310R, status="ok"):
    return [PhotoRecord(f"p{i}.jpg", status, lat, lon, h, ang, (0.01, 0.02, 0.03), camera, plane)
            for i, (lat, lon, h, ang, plane) in enumerate(POSES)]


def _ground_points(camera, lat, lon, h, angles, plane, n=9):
    """Points on the water plane seen over the whole photo (local ENU), through shoreviz's camera."""
    frame = LocalFrame(lat, lon, h)
    uu, vv = np.meshgrid(np.linspace(20, camera.width_px - 20, n), np.linspace(20, camera.height_px - 20, n))
    d = camera.ray(uu.ravel(), vv.ravel()) @ camera_from_enu(*angles)
    p = d * ((plane - h) / d[:, 2])[:, None]
    return frame, p


def _max_px_error(ji, p_enu, angles, camera=FC6310R):
    """Largest distance between orthority's pixels and shoreviz's (which culls the lens' non-monotonic corners)."""
    u, v = camera.project(p_enu, camera_from_enu(*angles)[None])
    ok = np.isfinite(u[0]) & np.isfinite(v[0])
    assert ok.sum() >= 0.9 * len(ok)
    return float(np.max(np.hypot(ji[0][ok] - u[0][ok], ji[1][ok] - v[0][ok])))


def _oty_camera(out, photo):
    from orthority import param_io
    from orthority.camera import create_camera

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        intr = param_io.read_oty_int_param(out / "int_param.yaml")
        ext = param_io.OtyReader(out / "ext_param.geojson").read_ext_param()
    e = ext[photo]
    ip = dict(intr[e["camera"]])
    return create_camera(ip.pop("cam_type"), **ip, xyz=e["xyz"], opk=e["opk"])


# --------------------------------------------------------------------------- the grid at each camera
@pytest.mark.parametrize("epsg,lat,lon", [(32756, -33.85, 153.5), (32634, 54.53, 18.55), (2193, -41.3, 174.8),
                                          (2180, 52.2, 21.0)])
def test_grid_rotation_and_scale_match_pyproj_factors(epsg, lat, lon):
    g = grid_crs(f"EPSG:{epsg}")
    gf = grid_frames(g, [lat], [lon], [50.0])
    f = Proj(CRS.from_epsg(epsg)).get_factors(lon, lat)
    # pyproj's meridian convergence: the angle from grid north to true north, counter-clockwise; ours: the
    # azimuth of grid north from true north, clockwise - the same number
    assert gf.convergence_deg[0] == pytest.approx(f.meridian_convergence, abs=1e-6)
    # conformal: k equal along meridian and parallel; 1 m at h = 50 m above the ellipsoid is R / (R + h) m on it
    assert f.meridional_scale == pytest.approx(f.parallel_scale, rel=1e-9)
    assert gf.scale[0] == pytest.approx(f.meridional_scale / (1 + 50.0 / 6.371e6), rel=2e-8)
    r = gf.grid_from_enu[0]
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-12) and r[2, 2] == 1.0


def test_the_rotation_differs_per_camera_across_a_flight():
    g = grid_crs("EPSG:32634")
    gf = grid_frames(g, [54.5, 54.5], [18.0, 19.5], [100.0, 100.0])
    assert abs(gf.convergence_deg[1] - gf.convergence_deg[0]) > 1.0  # 1.5 deg of longitude at 54.5 N


# --------------------------------------------------------------------------- the angles against orthority's code
def test_opk_convention_round_trips_through_orthority():
    orthority_or_skip()
    from orthority.param_io import _opk_to_rotation, _rotation_to_opk

    rng = np.random.default_rng(3)
    for _ in range(50):
        opk = (rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-np.pi, np.pi))
        assert np.allclose(rotation_from_opk(*opk), _opk_to_rotation(opk), atol=1e-14)
        r = world_from_patb((rng.uniform(-180, 180), rng.uniform(-20, 20), rng.uniform(-20, 20)), np.eye(3))
        assert np.allclose(opk_from_rotation(r), _rotation_to_opk(r), atol=1e-12)
        assert np.allclose(rotation_from_opk(*opk_from_rotation(r)), r, atol=1e-12)


def test_nadir_camera_facing_north_has_zero_opk_in_enu():
    r = world_from_patb((0.0, 0.0, 0.0), np.eye(3))
    assert np.allclose(opk_from_rotation(r), (0.0, 0.0, 0.0), atol=1e-12)
    # yaw 90 (image-up = East): kappa = -90 deg (PATB y axis turned clockwise onto East)
    assert np.degrees(opk_from_rotation(world_from_patb((90.0, 0.0, 0.0), np.eye(3)))[2]) == pytest.approx(-90.0)


# --------------------------------------------------------------------------- orthority reads the files
@pytest.mark.parametrize("crs", ["EPSG:32756", "EPSG:2193"])  # near the zone's centre; far outside NZTM (k 1.04)
def test_orthority_camera_puts_ground_points_where_shoreviz_does(tmp_path, crs):
    orthority_or_skip()
    out = tmp_path / "oty"
    export(_records(), "orthority", grid_crs(crs), out)
    worst = 0.0
    to_grid = Transformer.from_crs("EPSG:4979", CRS(crs).to_3d(), always_xy=True)
    for i, (lat, lon, h, ang, plane) in enumerate(POSES):
        cam = _oty_camera(out, f"p{i}.jpg")
        frame, p = _ground_points(FC6310R, lat, lon, h, ang, plane)
        la, lo, hh = frame.geodetic_from_enu(p)
        x, y, z = to_grid.transform(lo, la, hh)
        ji = cam.world_to_pixel(np.vstack([x, y, z]))
        worst = max(worst, _max_px_error(ji, p, ang))
    assert worst <= 0.1, worst


def test_without_the_height_scaling_orthority_is_off_by_more_than_the_target(tmp_path):
    """The grid's scale matters: the true heights in a UTM grid put the corners ~0.7 px off."""
    orthority_or_skip()
    out = tmp_path / "oty"
    export(_records()[:1], "orthority", grid_crs("EPSG:32756"), out, scale_heights=False)
    lat, lon, h, ang, plane = POSES[0]
    cam = _oty_camera(out, "p0.jpg")
    frame, p = _ground_points(FC6310R, lat, lon, h, ang, plane)
    la, lo, hh = frame.geodetic_from_enu(p)
    x, y, z = Transformer.from_crs("EPSG:4979", CRS("EPSG:32756").to_3d(), always_xy=True).transform(lo, la, hh)
    ji = cam.world_to_pixel(np.vstack([x, y, z]))
    assert _max_px_error(ji, p, ang) > 0.3


def test_interior_parameters_follow_orthority_pixel_convention(tmp_path):
    orthority_or_skip()
    cam = FrameCamera(4000, 3000, 2900.0, 2890.0, cx_px=12.5, cy_px=-7.25)
    rec = PhotoRecord("a.jpg", "ok", *POSES[0][:3], (0.0, 0.0, 0.0), None, cam, POSES[0][4])
    export([rec], "orthority", grid_crs("EPSG:32756"), tmp_path / "o")
    oty = _oty_camera(tmp_path / "o", "a.jpg")
    assert np.allclose(oty._K, cam.matrix, atol=1e-9)  # the principal point at W/2 + cx, H/2 + cy
    text = (tmp_path / "o" / "int_param.yaml").read_text()
    assert "type: pinhole" in text and "k1" not in text


def test_orthority_reads_the_csv_with_its_prj(tmp_path):
    orthority_or_skip()
    from orthority.param_io import CsvReader, OtyReader

    g = grid_crs("EPSG:32756")
    export(_records(), "orthority", g, tmp_path / "oty")
    export(_records(), "csv", g, tmp_path / "csv")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = CsvReader(str(tmp_path / "csv" / "exterior.csv")).read_ext_param()
        b = OtyReader(tmp_path / "oty" / "ext_param.geojson").read_ext_param()
    assert set(a) == set(b) == {"p0.jpg", "p1.jpg", "p2.jpg"}
    for k in a:
        assert np.allclose(a[k]["opk"], b[k]["opk"], atol=1e-9)  # degrees with 8 decimals
        assert np.allclose(a[k]["xyz"][:2], b[k]["xyz"][:2], atol=1e-4)


# --------------------------------------------------------------------------- ODM and the CSV: their grammar
def test_geo_txt_grammar_and_positions_to_a_centimetre(tmp_path):
    g = grid_crs("EPSG:32756")
    recs = _records()
    recs[1] = PhotoRecord(**{**recs[1].__dict__, "accuracy_m": (0.02, 0.03)})
    export(recs, "odm", g, tmp_path / "odm")
    lines = (tmp_path / "odm" / "geo.txt").read_text().splitlines()
    assert CRS.from_user_input(lines[0]) == CRS.from_epsg(32756)  # ODM: a PROJ string or an EPSG code
    back = Transformer.from_crs(CRS.from_epsg(32756).to_3d(), "EPSG:4978", always_xy=True)
    truth = Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)
    for line, r in zip(lines[1:], recs, strict=True):
        parts = line.split()
        assert parts[0] == r.photo and len(parts) in (7, 9)  # name x y z yaw pitch roll [horz vert]
        x, y, z = map(float, parts[1:4])
        e = np.array(back.transform(x, y, z)) - np.array(truth.transform(r.lon_deg, r.lat_deg, r.h_m))
        assert np.linalg.norm(e) < 0.01
        assert float(parts[5]) == pytest.approx(r.angles_deg[1] - 90.0, abs=1e-6)  # DJI gimbal pitch
    assert lines[2].split()[7:] == ["0.0200", "0.0300"]


def test_csv_columns_and_angle_std(tmp_path):
    export(_records(), "csv", grid_crs("EPSG:32756"), tmp_path / "c")
    rows = list(csv.DictReader((tmp_path / "c" / "exterior.csv").open()))
    assert len(rows) == 3
    r0 = rows[0]
    for k in ("filename", "x", "y", "z", "omega", "phi", "kappa", "gimbal_yaw_deg", "gimbal_pitch_deg",
              "gimbal_roll_deg", "std_yaw_deg", "std_pitch_deg", "std_roll_deg", "std_omega_deg"):
        assert r0[k] != "", k
    # the std of omega/phi/kappa propagated from yaw/pitch/roll: against a Monte Carlo of the same angles
    lat, lon, h, ang, _ = POSES[0]
    rot = grid_frames(grid_crs("EPSG:32756"), [lat], [lon], [h]).grid_from_enu[0]
    rng = np.random.default_rng(1)
    samples = np.array(ang) + rng.normal(size=(4000, 3)) * np.array([0.01, 0.02, 0.03])
    opk = np.degrees([opk_from_rotation(world_from_patb(a, rot)) for a in samples])
    for k, name in enumerate(("omega", "phi", "kappa")):
        assert float(r0[f"std_{name}_deg"]) == pytest.approx(np.std(opk[:, k]), rel=0.06), name
    CRS.from_wkt((tmp_path / "c" / "exterior.prj").read_text())


# --------------------------------------------------------------------------- heights
def test_vertical_crs_needs_its_geoid_or_a_geoid_height(tmp_path):
    with pytest.raises(InputError, match="geoid"):
        export(_records(), "odm", grid_crs("EPSG:32756+5711"), tmp_path / "a")
    rep = export(_records(), "odm", grid_crs("EPSG:32756+5711", geoid_height_m=22.5), tmp_path / "b")
    assert "AHD" in rep.height_datum
    ell = export(_records(), "odm", grid_crs("EPSG:32756"), tmp_path / "c")
    for a, b in zip(rep.exported, ell.exported, strict=True):
        assert a.xyz[2] == pytest.approx(b.xyz[2] - 22.5, abs=1e-6)
        assert a.xyz[:2] == pytest.approx(b.xyz[:2], abs=1e-6)
    assert "ellipsoidal" in ell.height_datum
    first = (tmp_path / "b" / "geo.txt").read_text().splitlines()[0]
    assert CRS.from_user_input(first).is_compound


# --------------------------------------------------------------------------- statuses, listing, atomic files
def test_only_ok_by_default_and_the_others_listed(tmp_path):
    recs = _records()
    recs[1] = PhotoRecord(**{**recs[1].__dict__, "status": "degenerate"})
    recs.append(PhotoRecord("e.jpg", "error", None, None, None))
    rep = export(recs, "odm", grid_crs("EPSG:32756"), tmp_path / "a")
    assert [p.record.photo for p in rep.exported] == ["p0.jpg", "p2.jpg"]
    listing = json.loads((tmp_path / "a" / "export.json").read_text())
    assert {s["photo"]: s["status"] for s in listing["skipped"]} == {"p1.jpg": "degenerate", "e.jpg": "error"}
    rep2 = export(recs, "odm", grid_crs("EPSG:32756"), tmp_path / "b", statuses=("ok", "degenerate"))
    assert len(rep2.exported) == 3
    assert not [f for f in os.listdir(tmp_path / "b") if f.startswith(".")]  # no temporary files left


# --------------------------------------------------------------------------- the command
def _result_json(path, status="ok", lat=SITE[0], lon=SITE[1], with_distortion=True, photo="p.jpg"):
    c = FC6310R
    cam = {"width_px": c.width_px, "height_px": c.height_px, "fx_px": c.fx_px, "fy_px": c.fy_px, "cx_px": c.cx_px,
           "cy_px": c.cy_px, "image_is_undistorted": False}
    if with_distortion:
        cam.update(k1=c.k1, k2=c.k2, p1=c.p1, p2=c.p2, k3=c.k3)
    ang = {"yaw_deg": 10.0, "pitch_deg": 2.0, "roll_deg": -1.0}
    data = {"photo": f"/flight/{photo}", "chart": "c.000", "status": status, "initial": ang,
            "corrected": ang if status in ("ok", "degenerate") else None,
            "std_deg": {"yaw_deg": 0.01, "pitch_deg": 0.01, "roll_deg": 0.02},
            "position": {"lat_deg": lat, "lon_deg": lon, "alt_m": 130.0}, "shore_height_m": 22.0, "camera": cam}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data))
    return path


def _batch(tmp_path):
    d = tmp_path / "flight"
    _result_json(d / "results" / "a.json", photo="a.jpg")
    _result_json(d / "results" / "b.json", status="failed", photo="b.jpg")
    (d / "summary.json").write_text("{}")
    return d


def test_export_command_on_a_batch_folder(tmp_path):
    d = _batch(tmp_path)
    r = CliRunner().invoke(app, ["export", str(d), "--format", "orthority", "--crs", "EPSG:32756", "--out",
                                 str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    assert "b.jpg (failed)" in r.output
    feats = json.loads((tmp_path / "o" / "ext_param.geojson").read_text())["features"]
    assert [f["properties"]["filename"] for f in feats] == ["a.jpg"]
    assert "k1:" in (tmp_path / "o" / "int_param.yaml").read_text()


def _one_line_exit_2(args):
    p = subprocess.run([sys.executable, "-m", "shoreviz", *args], capture_output=True, text=True)
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr, p.stderr
    return p.stderr


def test_bad_input_is_one_line_and_exit_2(tmp_path):
    d = _batch(tmp_path)
    out = str(tmp_path / "o")
    assert "unknown coordinate reference system" in _one_line_exit_2(
        ["export", str(d), "--format", "odm", "--crs", "EPSG:999999", "--out", out])
    assert "not projected" in _one_line_exit_2(
        ["export", str(d), "--format", "orthority", "--crs", "EPSG:4326", "--out", out])
    empty = tmp_path / "empty"
    (empty / "results").mkdir(parents=True)
    assert "no results" in _one_line_exit_2(["export", str(empty), "--format", "odm", "--out", out])
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine")
    assert "other files" in _one_line_exit_2(["export", str(d), "--format", "odm", "--out", str(busy)])
    r = CliRunner().invoke(app, ["export", str(d), "--format", "odm", "--out", str(busy), "--overwrite"])
    assert r.exit_code == 0 and (busy / "notes.txt").read_text() == "mine" and (busy / "geo.txt").exists()


ANNAPOLIS, TACOMA = (38.98, -76.48), (47.27, -122.42)  # UTM zones 18 and 10


def test_photos_in_two_utm_zones_are_refused_without_a_crs(tmp_path):
    d = tmp_path / "flight"
    _result_json(d / "results" / "a.json", lat=ANNAPOLIS[0], lon=ANNAPOLIS[1], photo="a.jpg")
    _result_json(d / "results" / "t.json", lat=TACOMA[0], lon=TACOMA[1], photo="t.jpg")
    err = _one_line_exit_2(["export", str(d), "--format", "odm", "--out", str(tmp_path / "o")])
    assert "2 UTM zones" in err and "EPSG:32618: a.jpg" in err and "EPSG:32610: t.jpg" in err and "--crs" in err
    assert not (tmp_path / "o").exists()
    # one zone's photos (the other's status not exported) take that zone
    _result_json(d / "results" / "t.json", status="failed", lat=TACOMA[0], lon=TACOMA[1], photo="t.jpg")
    r = CliRunner().invoke(app, ["export", str(d), "--format", "odm", "--out", str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "o" / "geo.txt").read_text().startswith("EPSG:32618\n")
    assert json.loads((tmp_path / "o" / "export.json").read_text())["warnings"] == []


def test_a_crs_given_for_photos_outside_its_area_warns_and_lists_them(tmp_path):
    d = tmp_path / "flight"
    _result_json(d / "results" / "a.json", lat=ANNAPOLIS[0], lon=ANNAPOLIS[1], photo="a.jpg")
    _result_json(d / "results" / "t.json", lat=TACOMA[0], lon=TACOMA[1], photo="t.jpg")
    p = subprocess.run([sys.executable, "-m", "shoreviz", "export", str(d), "--format", "odm", "--crs", "EPSG:32618",
                        "--out", str(tmp_path / "o"), "-q"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "warning" in p.stderr and "outside the area of use of EPSG:32618" in p.stderr and "t.jpg" in p.stderr
    assert "a.jpg" not in p.stderr
    (w,) = json.loads((tmp_path / "o" / "export.json").read_text())["warnings"]
    assert "t.jpg" in w and "a.jpg" not in w
    # a CRS covering both (WGS 84 geographic): no warning
    r = CliRunner().invoke(app, ["export", str(d), "--format", "odm", "--crs", "EPSG:4326", "--out",
                                 str(tmp_path / "o2")])
    assert r.exit_code == 0 and json.loads((tmp_path / "o2" / "export.json").read_text())["warnings"] == []


def _shoreviz(*args):
    p = subprocess.run([sys.executable, "-m", "shoreviz", *map(str, args)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p


def test_a_geocentric_result_exports_the_same_camera_as_a_geodetic_one(tmp_path):
    from shoreviz.synthetic import demo_scene
    from shoreviz.synthetic.drone import write_geojson

    photo, chart = tmp_path / "sim.jpg", tmp_path / "demo.geojson"
    _shoreviz("simulate", photo, "--yaw", "30", "--pitch", "4", "--roll", "-2", "--seed", "3")
    write_geojson(chart, demo_scene()[1])
    h = json.loads(photo.with_suffix(".truth.json").read_text())["shore_height_m"]
    opk = {}
    for frame in ("geodetic", "geocentric"):
        _shoreviz("correct", photo, "--chart", chart, "--shore-height", h, "--frame", frame, "--json",
                  tmp_path / f"{frame}.json", "--no-recording", "-q")
        data = json.loads((tmp_path / f"{frame}.json").read_text())
        assert data["frame"] == frame and data["photo_bytes"] == photo.stat().st_size
        _shoreviz("export", tmp_path / f"{frame}.json", "--format", "csv", "--out", tmp_path / frame, "-q")
        with open(tmp_path / frame / "exterior.csv", newline="") as f:
            (row,) = csv.DictReader(f)
        opk[frame] = np.array([float(row[k]) for k in ("omega", "phi", "kappa", "yaw_deg", "pitch_deg", "roll_deg")])
    # the two frames' angles differ by the geocentric frame's lean (0.18 deg at 54.5 N); the camera is one
    gd, gc = (json.loads((tmp_path / f"{f}.json").read_text())["corrected"] for f in ("geodetic", "geocentric"))
    assert abs(gd["pitch_deg"] - gc["pitch_deg"]) + abs(gd["roll_deg"] - gc["roll_deg"]) > 0.1
    assert np.max(np.abs(opk["geodetic"] - opk["geocentric"])) < 0.01, opk


def test_a_result_in_an_unknown_frame_is_refused(tmp_path):
    f = _result_json(tmp_path / "r.json")
    data = json.loads(f.read_text())
    data["frame"] = "ecef"
    f.write_text(json.dumps(data))
    err = _one_line_exit_2(["export", str(f), "--format", "csv", "--out", str(tmp_path / "o")])
    assert str(f) in err and "'ecef'" in err


def test_old_results_without_distortion_need_a_camera_for_orthority(tmp_path):
    f = _result_json(tmp_path / "r.json", with_distortion=False)
    r = CliRunner().invoke(app, ["export", str(f), "--format", "orthority", "--out", str(tmp_path / "o")])
    assert r.exit_code == 0
    listing = json.loads((tmp_path / "o" / "export.json").read_text())
    assert listing["n_exported"] == 0 and "--camera" in listing["skipped"][0]["why"]
    cam = tmp_path / "cam.txt"
    cam.write_text("2018-01-01;3670.0,3663.45,-2.89,-0.88,-0.262391,0.111511,0.000859802,-0.000259255,-0.0396721")
    r = CliRunner().invoke(app, ["export", str(f), "--format", "orthority", "--camera", str(cam), "--out",
                                 str(tmp_path / "o2")])
    assert r.exit_code == 0 and json.loads((tmp_path / "o2" / "export.json").read_text())["n_exported"] == 1


def test_positions_centres_export_through_the_same_formats(tmp_path):
    photos = [{"photo": f"p{i}.jpg", "at_lat_lon_h": [lat, lon, h], "at_deg": list(ang),
               "gnss_lat_lon_h": [lat + 1e-6, lon, h + 0.02], "gimbal_deg": list(ang), "rtk_std_m": [0.01, 0.01, 0.02]}
              for i, (lat, lon, h, ang, _) in enumerate(POSES)]
    pj = tmp_path / "positions.json"
    pj.write_text(json.dumps({"crs": "EPSG:32756", "model_format": "colmap", "photos": photos}))
    for centres in ("at", "gnss"):
        out = tmp_path / centres
        r = CliRunner().invoke(app, ["export", str(pj), "--format", "odm", "--crs", "EPSG:32756", "--centres",
                                     centres, "--out", str(out)])
        assert r.exit_code == 0, r.output
        lines = (out / "geo.txt").read_text().splitlines()
        assert len(lines) == 4 and len(lines[1].split()) == (9 if centres == "gnss" else 7)
    # orthority from positions needs a camera with its size
    r = CliRunner().invoke(app, ["export", str(pj), "--format", "orthority", "--crs", "EPSG:32756", "--out",
                                 str(tmp_path / "oty")])
    assert json.loads((tmp_path / "oty" / "export.json").read_text())["n_exported"] == 0
