"""The sea horizon (issue 23): its dip, finding it, telling it from haze, and the two angles it fixes."""

import math

import numpy as np
import pytest
from conftest import SHARED, need

from shoreviz.cameras import FrameCamera
from shoreviz.geo.frames import ats_from_camera, camera_from_enu
from shoreviz.geo.horizon import horizon_dip_deg, horizon_points_enu
from shoreviz.matcher.horizon import (
    fit_horizon,
    horizon_disagreement_deg,
    rotate_about_camera_axes,
    tilt_swing_between,
)

CAM = FrameCamera(1000, 700, 800.0, 800.0)


def test_dip_with_and_without_refraction():
    # geometric dip from 43 m: acos(R / (R + h)) ~ sqrt(2 h / R) = 0.2105 deg; refraction lowers it by sqrt(1 - k)
    assert horizon_dip_deg(43.0, 0.0) == pytest.approx(math.degrees(math.acos(6371000 / (6371000 + 43))), rel=1e-3)
    assert horizon_dip_deg(43.0, 0.13) == pytest.approx(horizon_dip_deg(43.0, 0.0) * math.sqrt(0.87), rel=1e-9)
    pts = horizon_points_enu(43.0, 0.13)
    elev = np.degrees(np.arctan2(pts[:, 2], np.hypot(pts[:, 0], pts[:, 1])))
    assert np.allclose(elev, -horizon_dip_deg(43.0, 0.13))


def _scene(rotation, dip_deg, sky=190.0, sea=90.0, noise=3.0, seed=0):
    """A camera's picture of sky over sea: each pixel by its ray's elevation."""
    v, u = np.mgrid[0:CAM.height_px, 0:CAM.width_px]
    rays = CAM.ray(u.ravel().astype(float), v.ravel().astype(float))
    enu = rays @ rotation
    elev = np.degrees(np.arcsin(enu[:, 2] / np.linalg.norm(enu, axis=1))).reshape(v.shape)
    img = np.where(elev > -dip_deg, sky, sea) + np.random.default_rng(seed).normal(0, noise, v.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


@pytest.mark.parametrize("tilt,swing", [(1.5, -0.8), (-1.0, 0.6), (0.3, 2.0)])
def test_a_sharp_horizon_gives_tilt_and_swing(tilt, swing):
    truth = camera_from_enu(40.0, 85.0, 1.0)  # looking 5 deg below the level
    img = _scene(truth, horizon_dip_deg(30.0))
    start = rotate_about_camera_axes(truth, tilt, swing)
    fit = fit_horizon(img, CAM, start, 30.0, CAM.fx_px * math.pi / 180)
    assert fit is not None and fit.sharp, fit and fit.reason
    d_tilt, d_swing = horizon_disagreement_deg(fit, truth)
    assert abs(d_tilt) < 0.02 and abs(d_swing) < 0.05, (d_tilt, d_swing)
    # the answer's azimuth stays the start's: the horizon does not fix it
    assert abs(ats_from_camera(fit.rotation)[0] - ats_from_camera(start)[0]) < 1.0


def test_a_soft_boundary_is_not_a_horizon():
    truth = camera_from_enu(40.0, 85.0, 1.0)
    img = _scene(truth, horizon_dip_deg(30.0)).astype(np.float32)
    import cv2

    hazy = cv2.GaussianBlur(img, (0, 0), 25.0)  # a boundary ~2 deg wide, like haze
    hazy = (190 + (hazy - 190) * 0.2).astype(np.uint8)  # and of low contrast
    fit = fit_horizon(hazy, CAM, rotate_about_camera_axes(truth, 0.5, 0.2), 30.0, CAM.fx_px * math.pi / 180)
    assert fit is not None and not fit.sharp and fit.reason



def test_the_horizon_under_a_stronger_ragged_cloud_base():
    """Clouds brighter than the sky, their base 0.8-2 deg above the horizon and ragged, over most of the
    view: in every profile of the wide first window the strongest darkening step is the cloud base,
    which is no level line. The horizon is the weaker step every profile also holds, and the one level
    line among them (the first pass weighs several steps per profile)."""
    truth = camera_from_enu(40.0, 85.0, 1.0)
    dip = horizon_dip_deg(30.0)
    v, u = np.mgrid[0:CAM.height_px, 0:CAM.width_px]
    enu = CAM.ray(u.ravel().astype(float), v.ravel().astype(float)) @ truth
    elev = np.degrees(np.arcsin(enu[:, 2] / np.linalg.norm(enu, axis=1))).reshape(v.shape)
    az = np.degrees(np.arctan2(enu[:, 0], enu[:, 1])).reshape(v.shape)
    base = -dip + 0.8 + 1.2 * np.abs(np.sin(np.radians(az) * 40.0))
    img = np.where(elev > base, 250.0, np.where(elev > -dip, 170.0, 110.0))
    img[(u < 0.15 * CAM.width_px) & (elev > -dip)] = 170.0  # a strip of clear sky
    img = np.clip(img + np.random.default_rng(3).normal(0, 3.0, img.shape), 0, 255).astype(np.uint8)
    for tilt, swing in ((1.2, -0.6), (-0.8, 0.9)):
        fit = fit_horizon(img, CAM, rotate_about_camera_axes(truth, tilt, swing), 30.0, CAM.fx_px * math.pi / 180)
        assert fit is not None and fit.sharp, fit and fit.reason
        d_tilt, d_swing = horizon_disagreement_deg(fit, truth)
        assert abs(d_tilt) < 0.02 and abs(d_swing) < 0.05, (d_tilt, d_swing)

REAL = SHARED / "data" / "real"


@pytest.mark.slow
def test_real_frames_sharp_tower_hazy_narrabeen():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    need(REAL / "duck_tower" / "truth.csv")
    import real_photos as rp

    from shoreviz.matcher.edges import decode_photo
    from shoreviz.sources.camera_files import read_camera_file

    seen_sharp = 0
    for fr in rp.frames({"tower", "narrabeen"}, None):
        if fr.site == "narrabeen" and not fr.photo.name.endswith(("0001.jpg", "0008.jpg", "0015.jpg")):
            continue
        grey = decode_photo(fr.photo)
        cam = FrameCamera(**read_camera_file(fr.camera, (grey.shape[1], grey.shape[0])))
        truth = camera_from_enu(*fr.truth_deg)
        start = camera_from_enu(*rp.gimbal_error_start(fr.truth_deg, np.random.default_rng(1)))
        fit = fit_horizon(grey, cam, start, fr.alt_m - fr.shore_height_m, cam.fx_px * math.pi / 180)
        if fr.site == "narrabeen":
            assert fit is not None and not fit.sharp, fr.photo.name  # the haze edge must never decide
        elif fit is not None and fit.sharp:
            seen_sharp += 1
            d_tilt, d_swing = horizon_disagreement_deg(fit, truth)
            assert abs(d_tilt) < 0.1 and abs(d_swing) < 0.25, (fr.photo.name, d_tilt, d_swing)
    assert seen_sharp >= 4


@pytest.mark.slow
def test_no_shoreline_in_view_gives_pitch_and_roll_from_a_sharp_horizon(tmp_path):
    import json
    import subprocess
    import sys

    tw = REAL / "duck_tower"
    photo = need(tw / "c4_1444314601_timex.jpg")
    import csv

    row = next(r for r in csv.DictReader((tw / "truth.csv").open()) if r["frame"] == photo.name)
    truth = camera_from_enu(float(row["yaw_deg"]), float(row["pitch_deg"]), float(row["roll_deg"]))
    start = rotate_about_camera_axes(truth, 0.8, 0.0)
    from shoreviz.geo.frames import angles_from_camera_rotation

    yaw, pitch, roll = angles_from_camera_rotation(start)
    # a shoreline behind the camera (west, inland, and 13 km north): none in view
    line = tmp_path / "behind.geojson"
    coords = [[-75.80, 36.15], [-75.80, 36.30], [-75.70, 36.30]]
    line.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": coords}}]}))
    out = tmp_path / "r.json"
    p = subprocess.run([sys.executable, "-m", "shoreviz", "correct", str(photo), "--chart", str(line), "--camera",
                        str(tw / "camera_c4.json"), "--shore-height", "0.4", "--lat", row["lat_deg"], "--lon",
                        row["lon_deg"], "--alt", row["height_navd88_m"], "--yaw", str(yaw), "--pitch", str(pitch),
                        "--roll", str(roll), "--json", str(out), "--no-recording", "-q"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    r = json.loads(out.read_text())
    assert r["status"] == "horizon_only", r["warnings"]
    c = r["corrected"]
    d_tilt, _d_swing = tilt_swing_between(camera_from_enu(c["yaw_deg"], c["pitch_deg"], c["roll_deg"]), truth)
    assert abs(d_tilt) < 0.1, d_tilt  # the start was 0.8 deg off in tilt
