"""``shoreviz demo --ship``: its embedded case is determined, and located right."""

import json
import subprocess
import sys

import numpy as np

from shoreviz.synthetic.panorama import ship_demo_case


def test_the_demo_case_solves_a_determined_heading(tmp_path):
    case = ship_demo_case(tmp_path / "bay.geojson", np.random.default_rng(7))
    assert case.solve == "heading"
    assert 0.5 < abs(case.heading_error_deg) <= 5.0  # a real correction to make
    assert max(abs(e) for e in case.position_error_m) <= 3.0  # GNSS-level position


def test_demo_ship_is_ok_and_within_a_tenth_of_a_degree(tmp_path):
    p = subprocess.run([sys.executable, "-m", "shoreviz", "demo", "--ship", "--no-recording", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    result = json.loads((tmp_path / "demo_panorama.json").read_text())
    truth = json.loads((tmp_path / "demo_panorama.truth.json").read_text())["truth"]
    assert result["status"] == "ok", result["warnings"]
    err = (result["corrected"]["heading_deg"] - truth["heading_deg"] + 180.0) % 360.0 - 180.0
    assert abs(err) < 0.1, err
    # determined: no rival heading, a narrow std, nothing to warn about (the result reports the
    # rival as locate's own rival_heading_deg or as the generic trust decision's runner-up)
    rival = result["trust"]["ambiguity"]["runner_up"] if "trust" in result else result["rival_heading_deg"]
    assert rival is None
    assert result["std"]["heading_deg"] < 0.15  # below the ship's trust tolerance
    assert not result["warnings"]
    assert "status ok" in p.stdout
