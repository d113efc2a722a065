"""Real inputs (issue 23): camera files in the field's conventions, pose files, azimuth/tilt/swing,
the height's datum and the sensor table."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import PHOTOS, SHARED, need

from shoreviz.drone.resolve import Overrides, camera_at_photo, resolve_camera
from shoreviz.errors import CameraError, InputError, MetadataError
from shoreviz.geo.frames import (
    ats_from_camera,
    camera_from_ats,
    camera_from_enu,
    rotation_angle_deg,
)
from shoreviz.sources.camera_files import read_camera_file
from shoreviz.sources.metadata import PhotoMetadata, read_metadata
from shoreviz.sources.poses import check_poses_cover, read_poses

REAL = SHARED / "data" / "real"
W, H = 4000, 2250
# one camera: fx 3000, fy 3010, principal point 12.5 px right of and 7.25 px below W/2, H/2
CENTRE = {"fx": 3000.0, "fy": 3010.0, "cx": 12.5, "cy": 7.25, "k1": -0.1, "k2": 0.02, "p1": 1e-4, "p2": -2e-4,
          "k3": 0.001}


def _write(tmp_path, name, data):
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return p


def _same(a: dict, b: dict):
    for k in ("fx_px", "fy_px", "cx_px", "cy_px", "k1", "k2", "p1", "p2", "k3"):
        assert a.get(k, 0.0) == pytest.approx(b.get(k, 0.0), abs=1e-9), k


def test_one_camera_in_every_convention(tmp_path):
    ref = read_camera_file(_write(tmp_path, "centre.json", CENTRE), (W, H))
    assert ref["cx_px"] == 12.5 and (ref["width_px"], ref["height_px"]) == (W, H)
    opencv = {**CENTRE, "convention": "opencv", "cx": W / 2 + 12.5, "cy": H / 2 + 7.25}
    _same(read_camera_file(_write(tmp_path, "opencv.json", opencv), (W, H)), ref)
    s = float(max(W, H))
    # OpenSfM: normalised by max(W, H) from the geometric centre ((W-1)/2, (H-1)/2)
    osfm = {"v2 dji fc220 4000 2250 brown 0.75": {
        "projection_type": "brown", "width": W, "height": H, "focal_x": 3000 / s, "focal_y": 3010 / s,
        "c_x": (12.5 + 0.5) / s, "c_y": (7.25 + 0.5) / s, "k1": -0.1, "k2": 0.02, "p1": 1e-4, "p2": -2e-4,
        "k3": 0.001}}
    _same(read_camera_file(_write(tmp_path, "cameras.json", osfm), (W, H)), ref)
    yaml_text = (f"cam:\n  type: brown\n  im_size: [{W}, {H}]\n  focal_len: [{3000 * 6.0 / s}, {3010 * 6.0 / s}]\n"
                 f"  sensor_size: [6.0, {6.0 * H / W}]\n  cx: {13.0 / s}\n  cy: {7.75 / s}\n"
                 "  k1: -0.1\n  k2: 0.02\n  p1: 0.0001\n  p2: -0.0002\n  k3: 0.001\n")
    _same(read_camera_file(_write(tmp_path, "int_param.yaml", yaml_text), (W, H)), ref)


def test_camera_files_that_do_not_fit_the_photo(tmp_path):
    # absolute pixels without the convention key: the principal point would be in the corner
    with pytest.raises(CameraError, match="convention"):
        read_camera_file(_write(tmp_path, "abs.json", {**CENTRE, "cx": W / 2, "cy": H / 2}), (W, H))
    with pytest.raises(CameraError, match="3840x2160"):
        read_camera_file(_write(tmp_path, "size.json", {**CENTRE, "width": 3840, "height": 2160}), (W, H))
    with pytest.raises(CameraError, match="unknown camera convention"):
        read_camera_file(_write(tmp_path, "conv.json", {**CENTRE, "convention": "colmap-ish"}), (W, H))
    with pytest.raises(CameraError, match="image size"):
        read_camera_file(_write(tmp_path, "nosize.json", {**CENTRE, "convention": "opencv"}), None)


def test_azimuth_tilt_swing_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(50):
        az, tilt, swing = rng.uniform(-180, 180), rng.uniform(5, 120), rng.uniform(-30, 30)
        r = camera_from_ats(az, tilt, swing)
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)
        back = ats_from_camera(r)
        assert rotation_angle_deg(camera_from_ats(*back), r) < 1e-5  # arccos of the trace: ~1e-6 deg resolution
        assert back[1] == pytest.approx(tilt, abs=1e-9)
    # swing 0 is the paper's yaw = azimuth, pitch = tilt, roll 0
    assert rotation_angle_deg(camera_from_ats(30.0, 70.0, 0.0), camera_from_enu(30.0, 70.0, 0.0)) < 1e-5


@pytest.mark.parametrize("site,convergence", [("narrabeen/truth.csv", -0.944), ("duck/truth_2hz.csv", -1.875)])
def test_azimuth_tilt_swing_against_the_shared_truth(site, convergence):
    # the truth files give both forms (the authors' grid azimuth turned by the grid's convergence)
    for r in csv.DictReader(need(REAL / site).open()):
        paper = camera_from_enu(float(r["yaw_deg"]), float(r["pitch_deg"]), float(r["roll_deg"]))
        ats = camera_from_ats(float(r["azimuth_grid_deg"]) - convergence, float(r["tilt_deg"]),
                              float(r["swing_deg"]))
        assert rotation_angle_deg(paper, ats) < 2e-3


def test_pose_files(tmp_path):
    rows = read_poses(need(REAL / "narrabeen" / "truth.csv"))
    assert len(rows) == 15
    r1 = rows["narrabeenFrames0001.jpg"]
    assert r1.height_datum == "ahd" and r1.alt_m == pytest.approx(98.858)
    assert (r1.yaw_deg, r1.pitch_deg, r1.roll_deg) == pytest.approx((9.0374, 76.5938, 1.7064))
    # the same pose as DJI gimbal angles and as azimuth/tilt/swing
    az, tilt, swing = ats_from_camera(camera_from_enu(9.0374, 76.5938, 1.7064))
    p = _write(tmp_path, "poses.csv", "photo,lat_deg,lon_deg,alt_m,convention,yaw_deg,pitch_deg,roll_deg,"
               "azimuth_deg,tilt_deg,swing_deg\n"
               f"a.jpg,-33.73,151.3,98.9,dji,9.0374,{76.5938 - 90},1.7064,,,\n"
               f"b.jpg,-33.73,151.3,98.9,ats,,,,{az},{tilt},{swing}\n")
    got = read_poses(p)
    for name in ("a.jpg", "b.jpg"):
        g = got[name]
        assert g.height_datum is None
        assert rotation_angle_deg(camera_from_enu(g.yaw_deg, g.pitch_deg, g.roll_deg),
                                  camera_from_enu(9.0374, 76.5938, 1.7064)) < 1e-6
    with pytest.raises(InputError, match="no row for c.jpg"):
        check_poses_cover(p, ["/x/a.jpg", "/y/c.jpg"])


@pytest.mark.parametrize("text,words", [
    ("photo,lat_deg,lon_deg,alt_m,yaw_deg,pitch_deg,roll_deg\na.jpg,1,2,x,0,0,0\n", "line 2"),
    ("photo,lat_deg,lon_deg,alt_m,convention,yaw_deg,pitch_deg,roll_deg\na.jpg,1,2,3,euler,0,0,0\n",
     "unknown angle convention"),
    ("photo,lat_deg,lon_deg,yaw_deg,pitch_deg,roll_deg\na.jpg,1,2,0,0,0\n", "height column"),
    ("photo,lat_deg,lon_deg,alt_m,heading\na.jpg,1,2,3,0\n", "angle columns"),
    ("photo,lat_deg,lon_deg,alt_m,yaw_deg,pitch_deg,roll_deg\na.jpg,1,2,3,0,0,0\na.jpg,1,2,3,0,0,0\n", "second"),
])
def test_bad_pose_files(tmp_path, text, words):
    with pytest.raises(InputError, match=words):
        read_poses(_write(tmp_path, "bad.csv", text))


def test_heights_in_two_datums_and_a_pose_file_without_the_photo(tmp_path):
    meta = PhotoMetadata(path=str(tmp_path / "a.jpg"), width_px=W, height_px=H)
    p = _write(tmp_path, "poses.csv", "photo,lat_deg,lon_deg,height_ahd_m,yaw_deg,pitch_deg,roll_deg\n"
               "a.jpg,-33.73,151.3,98.9,9,76,1\n")
    cam = _write(tmp_path, "cam.json", CENTRE)
    at = camera_at_photo(meta, Overrides(poses_file=str(p), camera_file=str(cam), height_datum="ahd"), 0.7)
    assert at.initial_deg == pytest.approx((9.0, 76.0, 1.0)) and at.frame.h_m == pytest.approx(98.9)
    with pytest.raises(MetadataError, match="two datums"):
        camera_at_photo(meta, Overrides(poses_file=str(p), camera_file=str(cam), height_datum="navd88"), 0.7)
    other = PhotoMetadata(path=str(tmp_path / "b.jpg"), width_px=W, height_px=H)
    with pytest.raises(MetadataError, match="no row for b.jpg"):
        camera_at_photo(other, Overrides(poses_file=str(p), camera_file=str(cam)), 0.7)
    # an RTK fix's AbsoluteAltitude is ellipsoidal: not AHD
    rtk = PhotoMetadata(path=str(tmp_path / "c.jpg"), width_px=W, height_px=H, lat_deg=-33.73, lon_deg=151.3,
                        alt_m=120.0, rtk_flag=50, gimbal_yaw_deg=9.0, gimbal_pitch_deg=-14.0, gimbal_roll_deg=0.0)
    with pytest.raises(MetadataError, match="two datums"):
        camera_at_photo(rtk, Overrides(camera_file=str(cam), height_datum="ahd"), 0.7)


def test_the_sensor_table_gives_an_approximate_camera():
    meta = read_metadata(need(PHOTOS / "DJI_0030.JPG"))  # FC300S, no DewarpData
    warnings: list = []
    cam = resolve_camera(meta, Overrides(), warnings)
    assert cam.fx_px == pytest.approx(3.61 / 6.17 * 4000)
    assert [w.code for w in warnings] == ["approximate_camera"]
    meta = read_metadata(need(PHOTOS / "DJI_Zenmuse_XT2_640_R_13mm.jpg"))
    with pytest.raises(MetadataError, match="--camera"):
        resolve_camera(meta, Overrides(), [])


def test_bad_real_inputs_through_the_cli(tmp_path):
    frame = need(REAL / "narrabeen" / "narrabeenFrames0001.jpg")
    line = REAL / "narrabeen" / "NARRABEEN_reference_shoreline.geojson"
    base = ["correct", frame, "--chart", line, "--shore-height", "0.7", "--no-recording",
            "--json", tmp_path / "out.json"]
    cases = [
        (["--camera", _write(tmp_path, "c.json", {**CENTRE, "width": 4000, "height": 2250}),
          "--poses", REAL / "narrabeen" / "truth.csv"], "4000x2250"),
        (["--camera", REAL / "narrabeen" / "camera_video.json",
          "--poses", _write(tmp_path, "p.csv", "photo,lat_deg,lon_deg,alt_m,yaw_deg,pitch_deg,roll_deg\n"
                                               "other.jpg,1,2,3,0,0,0\n")], "no row for narrabeenFrames0001.jpg"),
        (["--camera", REAL / "narrabeen" / "camera_video.json", "--poses", REAL / "narrabeen" / "truth.csv",
          "--height-datum", "navd88"], "two datums"),
    ]
    for extra, words in cases:
        p = subprocess.run([sys.executable, "-m", "shoreviz", *map(str, base + extra)], capture_output=True,
                           text=True, timeout=300)
        assert p.returncode == 2, p.stderr
        assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
        assert words in p.stderr, p.stderr
        assert not (tmp_path / "out.json").exists()


def test_lines_with_their_own_heights(tmp_path):
    import shapely

    from shoreviz.geo.frames import LocalFrame
    from shoreviz.geo.projection import lines_to_enu
    from shoreviz.sources.chart import read_shoreline

    p = tmp_path / "lines.geojson"
    p.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "deck"},
         "geometry": {"type": "LineString", "coordinates": [[-75.750, 36.183, 7.4], [-75.745, 36.1832, 7.4]]}},
        {"type": "Feature", "properties": {"name": "survey"},
         "geometry": {"type": "LineString", "coordinates": [[-75.752, 36.181, 0.0], [-75.752, 36.186, 0.0]]}}]}))
    lines = read_shoreline(p).lines
    assert sorted(shapely.has_z(g) for g in lines) == [False, True]
    frame = LocalFrame(36.1832, -75.7519, 79.0)
    enu = lines_to_enu(lines, frame, 0.4)
    heights = sorted(round(float(e[:, 2].mean()) + 79.0, 1) for e in enu)
    assert heights == [0.4, 7.4]  # the deck at its own height, the 2-D line at --shore-height
