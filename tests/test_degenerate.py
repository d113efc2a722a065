"""A straight quay filling the view: flagged before matching, degenerate after it."""

import json
import subprocess
import sys

import numpy as np
import pytest

from shoreviz.drone.pipeline import CorrectParams, correct
from shoreviz.synthetic import Pose, simulate_photo, straight_scene, write_geojson


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    d = tmp_path_factory.mktemp("straight")
    lat, lon = 47.27, -122.42
    # the quay as built is off its charted line by noise of its own (as real quays are; charted exactly,
    # the shared digitising wiggles would pin the slide, see tests/test_trust.py)
    scene, chart = straight_scene(lat, lon, 35.0, "quay", offset_m=8.0, seed=1, scene_jitter_m=0.15)
    cpath = d / "quay.geojson"
    write_geojson(cpath, chart)
    pose = Pose(lat, lon, 100.0, 120.0, 2.0, -1.0)
    sp = simulate_photo(d / "quay.jpg", scene, pose, (1.5, -0.8, 0.6), seed=2)
    return sp, cpath


def test_straight_quay_is_degenerate(straight):
    sp, chart = straight
    r = correct(sp.path, chart, CorrectParams(shore_height_m=0.0))
    codes = [w.code for w in r.warnings]
    assert "straight_shoreline" in codes
    assert "weakly_observable" in codes
    assert r.status == "degenerate"
    assert r.exit_code == 0 and r.corrected_deg is not None  # still reported, marked as such
    data = r.as_dict()
    assert data["shape"]["straight"] is True
    assert data["observability"]["weak"] is True
    # the undetermined combination slides the line along the quay: mostly pitch and roll
    w = np.array(list(data["observability"]["weakest_direction"].values()))
    assert np.hypot(w[1], w[2]) > 0.8


def test_check_shape_command(straight, tmp_path):
    sp, chart = straight
    out = tmp_path / "shape.json"
    p = subprocess.run([sys.executable, "-m", "shoreviz", "check-shape", "--chart", str(chart), "--lat", "47.27",
                        "--lon", "-122.42", "--alt", "100", "--yaw", "120", "--shore-height", "0", "--json", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    data = json.loads(out.read_text())
    assert data["shape"]["straight"] is True and data["warnings"][0]["code"] == "straight_shoreline"
    # reading the pose from the photo gives the same verdict
    p = subprocess.run([sys.executable, "-m", "shoreviz", "check-shape", sp.path, "--chart", str(chart),
                        "--shore-height", "0", "--json", "-"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["shape"]["straight"] is True
