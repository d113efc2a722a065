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
