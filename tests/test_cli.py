"""The command line as a user runs it: exit codes and one-line errors, no tracebacks."""

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from conftest import MD, PHOTOS, need, undecodable_copy

from shoreviz.synthetic import insert_xmp, write_geojson


def run(*args, cwd=None):
    p = subprocess.run([sys.executable, "-m", "shoreviz", *map(str, args)], capture_output=True, text=True,
                       cwd=cwd, timeout=300)
    return p.returncode, p.stdout, p.stderr


def _one_line_error(code, err, expected_code, *words):
    assert code == expected_code, err
    assert "Traceback" not in err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    text = " ".join(lines)
    assert text.startswith("shoreviz: error:"), err
    for w in words:
        assert w in text, (w, err)


def _small_photo(path, lat, lon, alt=100.0, tags=True):
    img = np.full((300, 400, 3), 90, np.uint8)
    ok, buf = cv2.imencode(".jpg", img)
    data = buf.tobytes()
    if tags:
        data = insert_xmp(data, {"GpsLatitude": f"{lat:+.8f}", "GpsLongtitude": f"{lon:+.8f}",
                                 "AbsoluteAltitude": f"{alt:+.2f}", "GimbalYawDegree": "+10.0",
                                 "GimbalPitchDegree": "-90.0", "GimbalRollDegree": "+0.0",
                                 "DewarpData": "2020-01-01;300,300,0,0,0,0,0,0,0", "DewarpFlag": "0"})
    path.write_bytes(data)
    return path


@pytest.fixture
def chart_lines(tmp_path):
    # two short shorelines 5 km apart: between them the chart has no shoreline in view
    import shapely

    p = tmp_path / "lines.geojson"
    write_geojson(p, [(shapely.LineString([(18.50, 54.50), (18.501, 54.5005)]), {}),
                      (shapely.LineString([(18.58, 54.53), (18.581, 54.5305)]), {})])
    return p


def test_help_lists_commands():
    code, out, _ = run("--help")
    assert code == 0
    for c in ("correct", "simulate", "demo"):
        assert c in out


def test_corrupt_jpeg(tmp_path, chart_lines):
    good = _small_photo(tmp_path / "a.jpg", 54.515, 18.54)
    bad = tmp_path / "corrupt.jpg"
    data = good.read_bytes()
    bad.write_bytes(data[: len(data) // 2])
    code, _, err = run("correct", bad, "--chart", chart_lines, "--shore-height", "0")
    _one_line_error(code, err, 2, "corrupt.jpg")
    text = tmp_path / "notes.jpg"
    text.write_text("hello")
    code, _, err = run("correct", text, "--chart", chart_lines, "--shore-height", "0")
    _one_line_error(code, err, 2, "notes.jpg", "not a JPEG")


def test_non_chart_file(tmp_path):
    photo = _small_photo(tmp_path / "a.jpg", 54.515, 18.54)
    chart = tmp_path / "chart.000"
    chart.write_text("this is not an S-57 cell")
    code, _, err = run("correct", photo, "--chart", chart, "--shore-height", "0")
    _one_line_error(code, err, 2, "chart.000")
    code, _, err = run("correct", photo, "--chart", tmp_path / "missing.000", "--shore-height", "0")
    assert code == 2 and "Traceback" not in err


def test_photo_outside_chart(tmp_path):
    photo = _small_photo(tmp_path / "far.jpg", 10.0, 10.0)
    code, _, err = run("correct", photo, "--chart", need(MD), "--shore-height", "0")
    _one_line_error(code, err, 2, "far.jpg", "outside the chart")


def test_missing_metadata(tmp_path, chart_lines):
    photo = _small_photo(tmp_path / "plain.jpg", 0, 0, tags=False)
    code, _, err = run("correct", photo, "--chart", chart_lines, "--shore-height", "0")
    _one_line_error(code, err, 2, "plain.jpg", "--lat")
    code, _, err = run("correct", photo, "--chart", chart_lines, "--shore-height", "0", "--lat", "54.515",
                       "--lon", "18.54", "--alt", "100", "--yaw", "0", "--pitch", "0", "--roll", "0")
    _one_line_error(code, err, 2, "--camera")
    # a real DJI photo without DewarpData, of a model the sensor table does not know
    code, _, err = run("correct", need(PHOTOS / "DJI_Zenmuse_XT2_640_R_13mm.jpg"), "--chart", chart_lines,
                       "--shore-height", "0")
    _one_line_error(code, err, 2, "DJI_Zenmuse_XT2_640_R_13mm.jpg", "--camera")
    # heights are required
    photo2 = _small_photo(tmp_path / "b.jpg", 54.515, 18.54)
    code, _, err = run("correct", photo2, "--chart", chart_lines)
    _one_line_error(code, err, 2, "--shore-height", "--geoid-height")
    # camera below the shoreline (e.g. a barometric AbsoluteAltitude)
    code, _, err = run("correct", need(PHOTOS / "DJI_Zenmuse_X3.JPG"), "--chart", chart_lines, "--shore-height",
                       "0", "--camera", _camera_file(tmp_path, 4000, 2250))
    _one_line_error(code, err, 2, "DJI_Zenmuse_X3.JPG", "altitude")


def _camera_file(tmp_path, w, h):
    p = tmp_path / "cam.json"
    p.write_text(json.dumps({"fx": 2300, "fy": 2300, "cx": 0, "cy": 0, "width": w, "height": h}))
    return p


def test_empty_shoreline(tmp_path):
    photo = _small_photo(tmp_path / "a.jpg", 54.515, 18.54)
    empty = tmp_path / "empty.geojson"
    empty.write_text('{"type": "FeatureCollection", "features": []}')
    code, _, err = run("correct", photo, "--chart", empty, "--shore-height", "0")
    _one_line_error(code, err, 2, "empty.geojson")


def test_no_shoreline_in_view_exit_3(tmp_path, chart_lines):
    photo = _small_photo(tmp_path / "mid.jpg", 54.515, 18.54)
    out = tmp_path / "r.json"
    code, _, err = run("correct", photo, "--chart", chart_lines, "--shore-height", "0", "--json", out)
    assert code == 3, err
    data = json.loads(out.read_text())
    assert data["status"] == "no_shoreline"
    assert data["corrected"] is None and data["correction"] is None
    assert "no_shoreline" in [w["code"] for w in data["warnings"]]  # (after barometric_altitude: no RtkFlag)


def test_bad_option_values(tmp_path, chart_lines):
    photo = _small_photo(tmp_path / "a.jpg", 54.515, 18.54)
    code, _, err = run("correct", photo, "--chart", chart_lines, "--shore-height", "0", "--method", "fast")
    _one_line_error(code, err, 2, "method")
    code, _, err = run("correct", photo, "--chart", chart_lines, "--shore-height", "0", "--features", "NOPE")
    _one_line_error(code, err, 2, "NOPE")


def test_simulate_then_correct(tmp_path):
    photo = tmp_path / "sim.jpg"
    code, out, err = run("simulate", photo, "--yaw", "30", "--pitch", "1", "--roll", "-1", "--ins-error",
                         "1.2,-0.6,0.4", "--seed", "3")
    assert code == 0, err
    truth = json.loads(photo.with_suffix(".truth.json").read_text())
    assert truth["truth"]["yaw_deg"] == 30.0
    from shoreviz.synthetic import demo_scene

    chart = tmp_path / "demo.geojson"
    write_geojson(chart, demo_scene()[1])
    before = photo.read_bytes()
    code, out, err = run("correct", photo, "--chart", chart, "--shore-height", truth["shore_height_m"], "--json", "-",
                         "-q")
    assert code == 0, err
    data = json.loads(out)
    for k, v in (("yaw_deg", 30.0), ("pitch_deg", 1.0), ("roll_deg", -1.0)):
        assert abs(data["corrected"][k] - v) < 0.05
    # the input photo was not modified
    assert photo.read_bytes() == before


def test_undecodable_photo_leaves_no_recording(tmp_path):
    """Metadata and chart are fine, so the recording is opened; then the pixels do not decode:
    one line naming the photo, exit 2, and nothing left in the recording's folder."""
    from shoreviz.cameras import FC6310R, FrameCamera
    from shoreviz.synthetic import DEMO_GEOID_HEIGHT_M, DEMO_ORIGIN, Pose, demo_scene, simulate_photo

    c, s = FC6310R, 4  # the drone camera at a quarter size: a fast photo
    small = FrameCamera(c.width_px // s, c.height_px // s, c.fx_px / s, c.fy_px / s, c.cx_px / s, c.cy_px / s,
                   c.k1, c.k2, c.p1, c.p2, c.k3)
    scene, lines = demo_scene()
    chart = tmp_path / "demo.geojson"
    write_geojson(chart, lines)
    truth = Pose(DEMO_ORIGIN[0], DEMO_ORIGIN[1], DEMO_GEOID_HEIGHT_M + 100.0, 60.0, -1.0, 2.0)
    good = simulate_photo(tmp_path / "good.jpg", scene, truth, (1.1, 0.6, -0.7), seed=3, camera=small).path
    good = Path(good)
    out = tmp_path / "recordings"
    code, _, err = run("correct", good, "--chart", chart, "--shore-height", DEMO_GEOID_HEIGHT_M, "--recording",
                       out / "good.rrd", "-q")
    assert code == 0, err
    assert [p.name for p in out.iterdir()] == ["good.rrd"]  # the control: a good photo leaves its recording
    bad = undecodable_copy(good, tmp_path / "pixels.jpg")
    before = bad.read_bytes()
    code, _, err = run("correct", bad, "--chart", chart, "--shore-height", DEMO_GEOID_HEIGHT_M, "--recording",
                       out / "pixels.rrd")
    _one_line_error(code, err, 2, "pixels.jpg")
    assert [p.name for p in out.iterdir()] == ["good.rrd"]
    assert bad.read_bytes() == before
