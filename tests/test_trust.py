"""The trust decision (shoreviz/matcher/trust.py): never a wrong answer reported `ok`.

Three rendered scenes (the paper's camera, clutter on): a quay with a long structure charted
parallel to it a few metres off and piers beyond it, a straight quay filling the view, and
a gently curved shore.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from shoreviz.drone.pipeline import CorrectParams, correct
from shoreviz.geo.frames import wrap_deg
from shoreviz.matcher.trust import TrustParams, mapped_std
from shoreviz.synthetic import (
    Pose,
    curved_shore_scene,
    quay_harbour_scene,
    simulate_photo,
    straight_scene,
    write_geojson,
)

LAT, LON = 47.27, -122.42


DEFAULTS = CorrectParams(shore_height_m=0.0)


def _run(tmp_path, name, scene_chart, pose, err, params=DEFAULTS):
    scene, chart = scene_chart
    cpath = tmp_path / f"{name}.geojson"
    write_geojson(cpath, chart)
    sp = simulate_photo(tmp_path / f"{name}.jpg", scene, pose, err, seed=2)
    r = correct(sp.path, cpath, params)
    e = np.array(r.corrected_deg) - np.array(pose.angles())
    e[0] = float(wrap_deg(e[0]))
    return r, e


def _off_quay(az_deg: float, off_m: float) -> tuple[float, float]:
    a = math.radians(az_deg)
    return LAT + off_m * -math.sin(a) / 111_000.0, LON + off_m * math.cos(a) / 75_000.0


@pytest.mark.slow
@pytest.mark.parametrize("seed", [5, 11])
def test_parallel_structure_is_ambiguous_or_right(tmp_path, seed):
    az = 30.0
    sc = quay_harbour_scene(LAT, LON, az, "parallel", gap_m=4.0, structure_width_m=3.0, seed=seed)
    lat, lon = _off_quay(az, 25.0)
    r, e = _run(tmp_path, "parallel", sc, Pose(lat, lon, 100.0, 75.0, 2.0, -1.0), (1.2, 0.8, -0.7))
    right = np.abs(e).max() <= 0.05
    print(f"parallel seed {seed}: {r.status} {r.trust.reasons} error {np.round(e, 4)} ratio "
          f"{r.trust.ambiguity.runner_up_ratio:.3f}")
    assert r.status == "ambiguous" or right, (r.status, e)
    assert not (r.status == "ok" and not right)
    data = r.as_dict()
    json.dumps(data, allow_nan=False)
    assert "runner_up_ratio" in data["trust"]["ambiguity"]
    if r.status == "ambiguous":
        assert r.exit_code == 4
        assert any(w.code == "ambiguous" for w in r.warnings) or "low_match" in r.trust.reasons


@pytest.mark.slow
def test_pier_row_is_ambiguous_or_right(tmp_path):
    """Eight finger piers 5 m apart: a shift by one spacing matches all but one pier."""
    az = 30.0
    sc = quay_harbour_scene(LAT, LON, az, "pier_row", n_piers=8, pier_spacing_m=5.0, pier_length_m=12.0,
                            pier_width_m=1.0, seed=6)
    lat, lon = _off_quay(az, 10.0)
    r, e = _run(tmp_path, "row", sc, Pose(lat, lon, 100.0, 75.0, 2.0, -1.0), (1.2, 0.8, -0.7))
    right = np.abs(e).max() <= 0.05
    print(f"pier row: {r.status} {r.trust.reasons} error {np.round(e, 4)} "
          f"ratio {r.trust.ambiguity.runner_up_ratio:.3f}")
    assert r.status == "ambiguous" or (right and r.status == "ok"), (r.status, e)
    if r.status == "ambiguous":
        assert r.exit_code == 4
        warn = [w for w in r.warnings if w.code == "ambiguous"]
        assert warn and "runner-up (yaw" in warn[0].message  # both poses named
        std = r.trust.std_deg
        assert np.all(np.abs(e) <= 2.0 * std), (e, std)  # the std covers the other basin


@pytest.mark.slow
def test_straight_quay_is_degenerate_with_a_wide_valley_and_an_honest_std(tmp_path):
    # the quay as built is off its charted line by 0.15 m of noise of its own (as real quays are): the
    # photo cannot pin the slide along it (charted exactly, the shared wiggles would)
    sc = straight_scene(LAT, LON, 35.0, "quay", offset_m=8.0, seed=1, scene_jitter_m=0.15)
    r, e = _run(tmp_path, "quay", sc, Pose(LAT, LON, 100.0, 120.0, 2.0, -1.0), (1.5, -0.8, 0.6))
    assert r.status == "degenerate", r.trust.reasons
    t = r.trust
    assert t.valley_halfwidth_deg > t.tolerance_deg
    data = r.as_dict()
    assert data["trust"]["valley_halfwidth_deg"] > 0.05
    std = np.array([data["std_deg"][k] for k in ("yaw_deg", "pitch_deg", "roll_deg")])
    assert np.all(np.abs(e) <= 2.0 * std), (e, std)
    assert np.all(std >= t.linearised_std_deg - 1e-12)  # the linearised std is a floor
    # the same rule through the identity is the same std: the azimuth/tilt/swing std is that rule
    # through the Jacobian of azimuth/tilt/swing (shoreviz/matcher/trust.py mapped_std)
    ru = t.ambiguity.runner_up
    diff = None if ru is None else np.array([float(wrap_deg(ru[0] - r.corrected_deg[0])),
                                             ru[1] - r.corrected_deg[1], ru[2] - r.corrected_deg[2]])
    assert np.allclose(mapped_std(t, r.observability, np.eye(3), diff, DEFAULTS.trust), t.std_deg, rtol=1e-9)
    assert set(data["std_ats_deg"]) == {"azimuth_deg", "tilt_deg", "swing_deg"}
    assert all(v is not None and v > 0 for v in data["std_ats_deg"].values())
    # the recording holds the valley profiles as series, equal to the JSON's scan
    from rerun.chunk import RrdReader

    from shoreviz.recording import Recorder

    rrd = tmp_path / "quay.rrd"
    with Recorder(rrd) as rec:
        rr_result = correct(r.setup.photo, r.setup.chart, CorrectParams(shore_height_m=0.0, keep_image=False),
                            observers=[rec])
    store = RrdReader(rrd).store()
    for k, vl in enumerate(rr_result.trust.valleys):
        values = []
        for c in store.stream().filter(content=f"/trust/valley/{k}", has_timeline="valley_offset").to_chunks():
            col = c.to_record_batch().column("Scalars:scalars").to_pylist()
            values += [v[0] if isinstance(v, list) else v for v in col]
        assert np.allclose(sorted(values), sorted(vl.cost))
    # a tolerance wider than the valley makes the same answer ok
    wide = CorrectParams(shore_height_m=0.0, trust=TrustParams(tolerance_deg=2.0 * t.valley_halfwidth_deg + 3.0))
    r2 = correct(r.setup.photo, r.setup.chart, wide)
    assert r2.trust.reasons == tuple(x for x in t.reasons if x != "wide_valley")


@pytest.mark.slow
def test_gently_curved_shore_that_matches_is_ok(tmp_path):
    sc = curved_shore_scene(LAT, LON, 35.0, radius_m=150.0, seed=3)
    r, e = _run(tmp_path, "curved", sc, Pose(LAT, LON, 100.0, 120.0, 2.0, -1.0), (1.5, -0.8, 0.6))
    assert np.abs(e).max() <= 0.05
    assert r.status == "ok", (r.trust.reasons, [v.halfwidth_deg for v in r.trust.valleys])
    assert r.exit_code == 0
    assert r.trust.match_share >= 0.5
    assert not any(w.code == "low_match" for w in r.warnings)


def test_tolerance_must_be_positive():
    with pytest.raises(ValueError, match="tolerance"):
        TrustParams(tolerance_deg=0.0)
