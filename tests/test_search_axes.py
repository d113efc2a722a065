"""The search's axes for an oblique camera (shoreviz/drone/axes.py, issue 23).

A camera 75 deg from the nadir looks along a curved beach. Its start is off by 2.5 deg of swing
about the optical axis (and 1 deg in azimuth and tilt). In the paper's angles a swing is mostly
roll and yaw in opposite senses (1 deg of swing is about 3.9 deg of each here), and a whole
``--sigma-max 3`` search reaches only about 1.5 deg of it; about the camera's own axes it reaches
the full range. The photo is drawn from the chart's line itself (land one grey, water another),
so the answer is known exactly.
"""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from shoreviz.cameras import ATTITUDE, FrameCamera, pixels_at
from shoreviz.cameras.pose import CameraAxesPose
from shoreviz.drone.axes import search_pose, tilt_from_nadir_deg
from shoreviz.drone.params import CorrectParams
from shoreviz.drone.pipeline import correct
from shoreviz.drone.resolve import Overrides
from shoreviz.errors import InputError
from shoreviz.geo.frames import (
    LocalFrame,
    angles_from_camera_rotation,
    ats_from_camera,
    camera_from_ats,
    camera_from_enu,
    rotation_angle_deg,
)
from shoreviz.matcher.search import SearchParams

LAT, LON, ALT = 47.27, -122.42, 100.0
CAM = FrameCamera(3000, 2000, 2500.0, 2500.0)
TRUTH = angles_from_camera_rotation(camera_from_ats(5.0, 75.0, 0.3))


def _beach() -> np.ndarray:
    """A curved beach 100 m below the camera, 150-2500 m ahead (ENU, m), the sea to its east."""
    y = np.linspace(150.0, 2500.0, 400)
    x = 60.0 + 2.5e-4 * (y - 1100.0) ** 2 - 250.0
    return np.column_stack([x, y, np.full_like(y, -ALT)])


def _photo(path, beach: np.ndarray) -> None:
    """Land (west of the beach, out to 900 m) and sea, drawn supersampled 4x at the truth."""
    far = beach.copy()
    far[:, 0] = -900.0
    ring = np.vstack([beach, far[::-1]])
    u, v = pixels_at(CAM, ATTITUDE, ring, TRUTH)
    s = 4
    big = np.full((CAM.height_px * s, CAM.width_px * s), 70, np.uint8)
    pts = np.round(((np.column_stack([u, v]) + 0.5) * s - 0.5) * 16).astype(np.int32)
    cv2.fillPoly(big, [pts], 170, lineType=cv2.LINE_8, shift=4)
    img = cv2.resize(big, (CAM.width_px, CAM.height_px), interpolation=cv2.INTER_AREA)
    img = np.clip(img.astype(np.int16) + np.random.default_rng(0).normal(0, 2, img.shape).astype(np.int16), 0, 255)
    cv2.imwrite(str(path), cv2.cvtColor(img.astype(np.uint8), cv2.COLOR_GRAY2BGR), [cv2.IMWRITE_JPEG_QUALITY, 95])


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    d = tmp_path_factory.mktemp("oblique")
    beach = _beach()
    lat, lon, _h = LocalFrame(LAT, LON, ALT).geodetic_from_enu(beach)
    chart = d / "beach.geojson"
    chart.write_text(json.dumps({"type": "FeatureCollection", "features": [{
        "type": "Feature", "properties": {}, "geometry": {
            "type": "LineString", "coordinates": np.column_stack([lon, lat]).tolist()}}]}))
    camera = d / "camera.json"
    camera.write_text(json.dumps({"fx": CAM.fx_px, "fy": CAM.fy_px, "cx": 0.0, "cy": 0.0}))
    photo = d / "frame.jpg"
    _photo(photo, beach)
    az, tilt, swing = ats_from_camera(camera_from_enu(*TRUTH))
    start = angles_from_camera_rotation(camera_from_ats(az + 1.0, tilt - 1.0, swing + 2.5))
    ov = Overrides(lat_deg=LAT, lon_deg=LON, alt_m=ALT, yaw_deg=start[0], pitch_deg=start[1], roll_deg=start[2],
                   camera_file=str(camera))
    return photo, chart, ov, start


def _error_deg(r) -> float:
    return rotation_angle_deg(camera_from_enu(*r.corrected_deg), camera_from_enu(*TRUTH))


def test_oblique_search_reaches_the_swing_in_the_camera_axes(scene):
    photo, chart, ov, start = scene
    assert tilt_from_nadir_deg(start) > 70.0
    params = CorrectParams(shore_height_m=0.0, search_axes="auto")
    assert isinstance(search_pose(start, params), CameraAxesPose)  # "auto" picks the camera's axes here
    r = correct(photo, chart, params, ov)
    assert r.corrected_deg is not None
    assert _error_deg(r) < 0.05, (r.status, _error_deg(r), [w.code for w in r.warnings])
    assert not any(w.code == "search_limit" for w in r.warnings)
    # every level is reported in the paper's angles, as the JSON contract says: its best candidate
    # among its candidates, and the first level's best within its reach of the start
    it = r.iterations[-1]
    assert it.pose is ATTITUDE
    assert np.min(np.abs(it.candidates[:, :3] - np.asarray(it.best)).sum(axis=1)) < 1e-9
    first = r.iterations[0]
    assert rotation_angle_deg(camera_from_enu(*first.best), camera_from_enu(*start)) <= 3.0 * np.sqrt(3) + 1e-6
    assert set(r.as_dict()["iterations"][0]) >= {"yaw_deg", "pitch_deg", "roll_deg"}


def test_the_paper_axes_fall_short_of_the_same_swing(scene):
    """The same photo and start searched in the paper's yaw, pitch, roll: the grid cannot reach
    2.5 deg of swing (the defect the camera axes mend; a measurement, not a wish)."""
    photo, chart, ov, _start = scene
    r = correct(photo, chart, CorrectParams(shore_height_m=0.0, search_axes="paper"), ov)
    assert r.corrected_deg is None or _error_deg(r) > 0.3


def test_near_the_nadir_the_paper_axes_stay():
    assert search_pose((120.0, 3.0, -2.0), CorrectParams(shore_height_m=0.0, search_axes="auto")) is ATTITUDE
    assert search_pose((120.0, 80.0, 0.0), CorrectParams(shore_height_m=0.0)) is ATTITUDE  # the default
    assert search_pose((120.0, 80.0, 0.0), CorrectParams(shore_height_m=0.0, search_axes="paper")) is ATTITUDE
    paper = CorrectParams(shore_height_m=0.0, search=SearchParams(method="paper"))
    assert search_pose((120.0, 80.0, 0.0), paper) is ATTITUDE  # the paper's Algorithm 1 searches its own angles
    assert isinstance(search_pose((120.0, 3.0, 0.0), CorrectParams(shore_height_m=0.0, search_axes="camera")),
                      CameraAxesPose)
    with pytest.raises(InputError):
        CorrectParams(search_axes="diagonal")


def test_camera_axes_round_trip():
    pose = CameraAxesPose((9.04, 76.59, 1.71))
    turns = np.array([[0.3, -0.7, 1.2], [0.0, 0.0, 0.0], [-2.0, 1.0, 0.5]])
    for t, a in zip(turns, pose.attitude(turns)):
        assert np.allclose(pose.turns_to(a), t, atol=1e-9)
    # about the optical axis is a pure swing: tilt and azimuth of the optical axis stay
    a = pose.attitude(np.array([[0.0, 0.0, 1.0]]))[0]
    before = ats_from_camera(camera_from_enu(*pose.start_deg))
    after = ats_from_camera(camera_from_enu(*a))
    assert abs(after[0] - before[0]) < 1e-9 and abs(after[1] - before[1]) < 1e-9
    assert abs(abs(after[2] - before[2]) - 1.0) < 1e-9


def _valley_trust(direction, halfwidth_deg, saturated=False):
    from types import SimpleNamespace

    valley = SimpleNamespace(halfwidth_tolerance_deg=halfwidth_deg, direction=tuple(direction), words="swing",
                             saturated=saturated)
    return SimpleNamespace(valleys=(valley,), tolerance_deg=0.05)


@pytest.mark.parametrize("halfwidth,saturated,kept", [
    (2.0, True, 1.0),  # flat to the scan's end: the start's value
    (0.4, True, 0.4),  # ... as far as the valley reaches
    (2.0, False, 0.8),  # a valley of +-2 against the start's +-1: 4 / (4 + 1) of the way
    (0.5, False, 0.2),  # +-0.5 against +-1: a fifth of the way
])
def test_degenerate_answer_moves_toward_the_start_along_its_valley(halfwidth, saturated, kept):
    """Along a valley the photo hardly tells answers apart: the answer moves toward the start's
    value there by the share the precisions give (all of it where the valley is flat), as far as
    the valley reaches, and keeps its own across it."""
    from shoreviz.drone.pipeline import keep_start_along_valleys

    axes = CameraAxesPose(TRUTH)
    start = tuple(axes.attitude(np.array([[0.3, 0.5, 1.0]]))[0])  # turned about the answer camera's axes
    # the valley: the turn about the optical axis, as a direction of the paper's angles
    d = np.subtract(axes.attitude(np.array([[0.0, 0.0, 0.01]]))[0], TRUTH) / 0.01
    warnings: list = []
    out = keep_start_along_valleys(TRUTH, start, _valley_trust(d / np.linalg.norm(d), halfwidth, saturated),
                                   warnings, prior_std_deg=1.0)
    assert np.allclose(axes.turns_to(out), (0.0, 0.0, kept), atol=2e-3)  # toward the start's swing only
    assert [w.code for w in warnings] == ["start_kept"]
    # a valley within the tolerance is not a valley: the answer stays
    assert keep_start_along_valleys(TRUTH, start, _valley_trust(d / np.linalg.norm(d), 0.04), [], 1.0) == TRUTH
