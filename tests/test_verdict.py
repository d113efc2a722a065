"""The one verdict (shoreviz/matcher/trust.py) on any pose model, and the one status enum and exit codes."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from shoreviz.cameras.frame import FrameCamera
from shoreviz.cameras.pose import pixels_at
from shoreviz.drone.report import CorrectionResult
from shoreviz.geo.frames import camera_from_enu_batch
from shoreviz.matcher.edges import EdgeParams, edge_map_from_image
from shoreviz.matcher.observability import observability
from shoreviz.matcher.search import SearchParams, search
from shoreviz.matcher.trust import Space, TrustParams, assess_trust, decide
from shoreviz.ship.locate import LocateResult
from shoreviz.ship.state import ShipPose
from shoreviz.status import EXIT_CODES, Status

ROOT = Path(__file__).resolve().parents[1]


def test_every_status_has_the_same_exit_code_in_every_command():
    assert set(EXIT_CODES) == set(Status)
    assert EXIT_CODES[Status.AMBIGUOUS] == 4
    assert EXIT_CODES[Status.OK] == EXIT_CODES[Status.DEGENERATE] == 0
    assert EXIT_CODES[Status.NO_SHORELINE] == EXIT_CODES[Status.FAILED] == 3
    for s in Status:
        for result in (LocateResult, CorrectionResult):
            assert result.exit_code.fget(SimpleNamespace(status=s)) == EXIT_CODES[s], (result, s)
            assert result.exit_code.fget(SimpleNamespace(status=s.value)) == EXIT_CODES[s]


def test_no_status_is_spelt_as_a_bare_string():
    names = "|".join(s.value for s in Status)
    bare = re.compile(rf"""status\w*\s*(==|!=|in)\s*\(?\s*["']({names})["']|STATUSES\s*=""")
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in (ROOT / "shoreviz").rglob("*.py")
            for i, line in enumerate(p.read_text().splitlines(), 1) if bare.search(line)]
    assert not hits, hits


def test_space_works_in_search_units_and_wraps_angles():
    sp = Space(ShipPose(True, heading_scale=0.2, metres_per_deg=10.0))
    x = sp.to_search([359.9, 5.0, -10.0])
    assert x == pytest.approx([1799.5, 0.5, -1.0])
    d = sp.diff(sp.to_search([0.1, 0.0, 0.0]), x)
    assert sp.to_params(d) == pytest.approx([0.2, -5.0, 10.0])
    assert sp.keys() == ["heading_deg", "east_m", "north_m"]
    assert TrustParams(tolerance_deg=0.05).tolerances(ShipPose(True, heading_scale=0.2)) == pytest.approx(
        {"heading_deg": 0.01, "east_m": 0.5, "north_m": 0.5})


def test_an_answer_whose_own_std_nears_the_tolerance_is_degenerate_for_the_drone():
    from shoreviz.drone.params import DRONE_TRUST

    # narrow valleys (0.039 deg against 0.05), a linearised yaw std of 0.044 deg: calibrate_trust's seed 7 #69,
    # a pier row 0.114 deg off, was ok
    args = ([0.039, 0.012], [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)], 0.4, None, 0.88, [0.044, 0.009, 0.014])
    status, reasons, std = decide(*args, DRONE_TRUST)
    assert status == Status.DEGENERATE and reasons == ("wide_std",)
    assert std == pytest.approx([0.044, 0.012, 0.014])
    # below 0.75 tolerances (0.0375 deg) it stays ok; the rule is off where not calibrated (the ship's default)
    ok = decide([0.030, 0.012], [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)], 0.4, None, 0.88, [0.034, 0.009, 0.014],
                DRONE_TRUST)
    assert ok[0] == Status.OK and ok[1] == ()
    assert decide(*args, TrustParams())[0] == Status.OK
    # in search units: the ship's east std of 4 m is 0.4 search deg at 10 m per search deg
    ship = decide([0.01], [(1.0, 0.0, 0.0)], 0.0, None, 1.0, [0.001, 4.0, 0.1],
                  TrustParams(tolerance_deg=0.5, max_std_tolerances=0.75), (1.0, 10.0, 10.0))
    assert ship[0] == Status.DEGENERATE and ship[1] == ("wide_std",)
    with pytest.raises(ValueError, match="max_std_tolerances"):
        TrustParams(max_std_tolerances=0.0)


def test_decide_is_one_rule_in_search_units_with_the_std_in_each_parameters_unit():
    p = TrustParams(tolerance_deg=0.05)
    scale = (0.2, 10.0, 10.0)
    # a valley 0.2 search deg wide along east: 2 m of east is undetermined
    status, reasons, std = decide([0.2, 0.01], [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)], 0.0, None, 1.0,
                                  [0.001, 0.1, 0.1], p, scale)
    assert status == Status.DEGENERATE and reasons == ("wide_valley",)
    assert std == pytest.approx([0.002, 2.0, 0.1])
    # the same measurements at scale 1 are the drone's decision
    a = decide([0.02, 0.01], [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)], 0.9, [0.3, 0.0, 0.0], 1.0, [0.001] * 3, p)
    b = decide([0.02, 0.01], [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)], 0.9, [0.3, 0.0, 0.0], 1.0, [0.001] * 3, p,
               (1.0, 1.0, 1.0))
    assert a[0] == b[0] == Status.AMBIGUOUS and np.array_equal(a[2], b[2])
    # a runner-up along a wide valley is its other end (degenerate), in search units: 5 m east is 0.5 along east
    st, _, _ = decide([0.6, 0.01], [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)], 0.9, [0.0, 5.0, 0.0], 1.0, [0.001] * 3, p,
                      scale)
    assert st == Status.DEGENERATE



def test_a_poor_match_is_ambiguous_even_with_a_wide_valley():
    """low_match outranks wide_valley: a partial fit may be of the wrong thing as a whole (exit 4), not one
    undetermined combination of an answer otherwise right (exit 0). Until session 15 the valley won: a Duck
    frame 7 deg off, 17% of its chart line matched, with a runner-up along its valley, exited 0 `degenerate`."""
    p = TrustParams(tolerance_deg=0.05)
    dirs = [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]
    st, reasons, _ = decide([0.6, 0.01], dirs, 0.0, None, 0.17, [0.001] * 3, p)
    assert st == Status.AMBIGUOUS and reasons == ("low_match", "wide_valley")
    # the Duck frame's reasons: a runner-up along the wide valley, a poor match
    st, reasons, _ = decide([0.6, 0.01], dirs, 0.9, [0.0, 0.5, 0.0], 0.17, [0.001] * 3, p)
    assert st == Status.AMBIGUOUS and reasons == ("runner_up", "low_match", "wide_valley")
    # with a good match the same valley is degenerate, and its runner-up the valley's other end
    assert decide([0.6, 0.01], dirs, 0.0, None, 0.9, [0.001] * 3, p)[0] == Status.DEGENERATE
    assert decide([0.6, 0.01], dirs, 0.9, [0.0, 0.5, 0.0], 0.9, [0.001] * 3, p)[0] == Status.DEGENERATE

@dataclass(frozen=True)
class PanTilt:
    """A two-parameter pose that is not the drone's three angles: pitch ("pan", 2 deg per search
    degree) and roll ("tilt") of a camera at a fixed yaw of 30 deg."""

    names: tuple[str, ...] = ("pan", "tilt")
    units: tuple[str, ...] = ("deg", "deg")
    scale: tuple[float, ...] = (2.0, 1.0)

    def poses(self, params):
        a = np.radians(np.atleast_2d(np.asarray(params, dtype=float)))
        return camera_from_enu_batch(np.full(len(a), np.radians(30.0)), a[:, 0], a[:, 1]), None


def test_trust_decides_on_a_pose_model_of_two_parameters():
    cam = FrameCamera(1200, 800, 1000.0, 1000.0)
    pose = PanTilt()
    # a curved shore 100 m below, and its edge drawn at the true pose
    t = np.linspace(-1.2, 1.2, 1500)
    pts = np.column_stack([60 * np.sin(t), 60 * np.cos(t) - 20.0, np.full_like(t, -100.0)]).astype(np.float32)
    truth = np.array([1.0, -0.6])
    u, v = pixels_at(cam, pose, pts, truth)
    img = np.full((800, 1200), 40, np.uint8)
    ok = np.isfinite(u)
    poly = np.column_stack([u[ok], v[ok]]).astype(np.int32)
    cv2.fillPoly(img, [np.vstack([poly, [[1199, 0], [0, 0]]])], 200)
    em = edge_map_from_image(cv2.GaussianBlur(img, (3, 3), 0.8), EdgeParams())
    sp = SearchParams(sigma_max_deg=1.0, common_support=False)
    its = list(search(pts, cam, em, (0.0, 0.0), sp, pose=pose))
    answer = its[-1].best
    assert np.abs(np.array(answer) - truth).max() < 0.05
    obs = observability(its[-1].points_enu, np.zeros(len(pts), int), cam, answer, its[-1].found, its[-1].d_min_px,
                        pose=pose)
    tr = assess_trust(pts, None, cam, em, answer, its, obs, sp, TrustParams(), pose)
    assert tr is not None and tr.status == Status.OK, (tr.reasons if tr else None)
    assert len(tr.valleys) == 2 and all(len(v.direction) == 2 for v in tr.valleys)
    d = tr.as_dict()
    assert set(d["std_deg"]) == {"pan_deg", "tilt_deg"} and set(d["tolerance"]) == {"pan_deg", "tilt_deg"}
    assert d["tolerance"]["pan_deg"] == pytest.approx(0.1)
    assert set(d["timings_s"]) == {"valley", "runner_up_seeds", "runner_up_descents"}


def test_valleys_are_measured_in_degrees_of_rotation():
    """The tolerance is a rotation: at nadir a search degree along any direction turns the camera
    by about a degree; for an oblique camera the yaw-and-roll direction turns it far less (both
    turn it about nearly one axis), the opposite direction more."""
    import numpy as np

    from shoreviz.cameras.pose import ATTITUDE

    for d in ((1, 0, 0), (0, 1, 0), (0, 0, 1), (0.6, 0.0, 0.8)):
        assert abs(ATTITUDE.rotation_per_unit((30.0, 0.0, 0.0), d) - 1.0) < 0.02
    s = np.sqrt(0.5)
    along = ATTITUDE.rotation_per_unit((10.0, 77.0, 2.0), (s, 0.0, s))
    across = ATTITUDE.rotation_per_unit((10.0, 77.0, 2.0), (s, 0.0, -s))
    assert along < 0.3 < 1.2 < across, (along, across)
    assert abs(ATTITUDE.rotation_per_unit((10.0, 77.0, 2.0), (0.0, 1.0, 0.0)) - 1.0) < 0.01  # pitch


def test_decide_compares_the_tolerance_with_the_rotation():
    # 0.2 search deg along a direction worth 0.1 deg of rotation per search deg: 0.02 deg, within 0.05
    st, reasons, _ = decide([0.2, 0.01], [(0.7, 0.0, 0.7), (1.0, 0.0, 0.0)], 0.0, None, 1.0, [0.001] * 3,
                            TrustParams(tolerance_deg=0.05), metrics=[0.1, 1.0])
    assert str(st) == "ok" and "wide_valley" not in reasons
    st, reasons, _ = decide([0.2, 0.01], [(0.7, 0.0, 0.7), (1.0, 0.0, 0.0)], 0.0, None, 1.0, [0.001] * 3,
                            TrustParams(tolerance_deg=0.05))
    assert str(st) == "degenerate" and "wide_valley" in reasons
