"""Real frames with GCP truth (issue 23): whatever the answer, never a wrong ``ok``.

Each frame starts from its truth turned by a gimbal-like error (benchmarks/real_photos.py) and is
corrected as a user runs it; the test fails if the status is ``ok`` while the answer is further
from the truth than the site's tolerance (1.0 deg at Narrabeen, whose truth is loose; 0.3 deg at
Duck). It runs a few frames of each site; the benchmark runs them all."""

import sys
from pathlib import Path

import pytest
from conftest import SHARED, need

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

REAL = SHARED / "data" / "real"


@pytest.mark.slow
@pytest.mark.parametrize("site,index", [("narrabeen", 0), ("narrabeen", 9), ("still", 0), ("duck", 2),
                                        ("duck+pier", 0), ("tower", 4), ("tower", 6)])
def test_no_wrong_ok_on_real_frames(tmp_path, site, index):
    need(REAL / "narrabeen" / "truth.csv")
    import real_photos as rp

    frames = rp.frames({site}, None, rp.duck_pier_chart(tmp_path / "pier.geojson"))
    row = rp.run_one((frames[index], 0, {}))
    assert row["status"] != "error", row
    if row["status"] == "ok":
        assert row["error_deg"] <= rp.TOL_DEG[site], row


@pytest.mark.slow
@pytest.mark.parametrize("index", [1, 8])
def test_water_edges_bring_narrabeen_within_reach(tmp_path, index):
    """Grey Canny (150, 225) puts these frames 7-9 deg off (the building front behind the beach);
    the water/land edges put them within 1.5 deg of the GCP solution (itself good to a few tenths
    in azimuth and tilt, about 1 deg in swing), and never a wrong ok."""
    need(REAL / "narrabeen" / "truth.csv")
    import real_photos as rp

    frame = rp.frames({"narrabeen"}, None)[index]
    row = rp.run_one((frame, 0, {"edges": "water"}))
    assert row["edges"] == "water", row
    assert row["error_deg"] < 1.5, row
    az, tilt, _swing = row["ats_error_deg"]
    s_az, s_tilt, s_swing = row["std_ats_deg"]
    # azimuth and tilt within 1.0 / 0.5 deg, or their std says they are not fixed (a degenerate
    # answer moves toward the start along a wide valley: then the std covers the error)
    assert abs(az) < max(1.0, 2.0 * s_az) and abs(tilt) < max(0.5, 2.0 * s_tilt), row
    # the std read as azimuth / tilt / swing says what the beach fixes: not the swing about the axis
    assert s_swing > 1.0 > min(s_az, s_tilt), row
    assert s_swing > max(s_az, s_tilt), row
    if row["status"] == "ok":
        assert row["error_deg"] <= rp.TOL_DEG["narrabeen"], row


@pytest.mark.slow
def test_unmatched_shoreline_gives_way_to_a_sharp_horizon(tmp_path):
    """A tower camera whose survey line lies in smooth timex water (no image evidence): the
    shoreline does not match, the sharp horizon gives tilt and swing (horizon_only), good to
    0.1 deg in tilt and 0.35 deg in swing against the GCP truth (good to about 0.1 deg)."""
    need(REAL / "duck_tower" / "truth.csv")
    import real_photos as rp

    frame = next(f for f in rp.frames({"tower"}, None) if f.photo.name == "c2_1444314601_timex.jpg")
    row = rp.run_one((frame, 0, {}))
    assert row["status"] == "horizon_only", row
    _az, tilt, swing = row["ats_error_deg"]
    assert abs(tilt) < 0.1 and abs(swing) < 0.35, row


@pytest.mark.slow
@pytest.mark.parametrize("site", ["narrabeen", "duck"])
def test_gcps_fit_the_truth_through_our_camera_model_and_fix_the_swing(site):
    """The authors' GCPs, projected through shoreviz's camera model at the truth, land on their
    picks (the conversion of the truth and the camera file's convention); with the position held,
    a swing 3 deg off misses them by far more than the picks' noise: the survey line's preferred
    swing at Narrabeen (3-4 deg off) is a wrong one (benchmarks/real_gcp_swing.py)."""
    need(REAL / "narrabeen" / "truth.csv")
    import numpy as np
    import real_gcp_swing as gs

    c = gs.gcp_case(site)
    az0, t0, s0 = c.truth_ats_deg
    at_truth = float(gs.rms_px(c.camera, c.gcps_enu_m, c.picks_px, np.array([az0]), np.array([t0]), s0)[0])
    assert at_truth < 1.5  # the authors' own reprojection: 1.07 px RMS at Duck, <= 1.2 px at Narrabeen
    off, _a, _t = gs.best_fit(c.camera, c.gcps_enu_m, c.picks_px, az0, t0, s0 + 3.0)
    assert off > 10 * at_truth
