"""Photos of low contrast: the paper's fixed Canny thresholds (150/225) find no shoreline when land
and water lie 25 grey levels apart; the robust method then finds the edges again at thresholds
adapted to the photo (EdgeParams.fallback_percentile) and says so (warning ``edges_adapted``).

Photos: 5472 x 3648 (the paper's camera), clutter on, over both shared charts, land 95-115 and
water 70-90 grey (the renderer's defaults: 150-185 and 45-75).
"""

import dataclasses

import numpy as np
import pytest
from conftest import MD, WA, need

from shoreviz.drone.pipeline import BaseObserver, CorrectParams, correct
from shoreviz.geo.frames import wrap_deg
from shoreviz.synthetic import RenderParams, pick_views, scene_from_chart, simulate_photo

LOW = RenderParams(land_grey=(95.0, 115.0), water_grey=(70.0, 90.0))


def _photo(folder, chart, seed, render):
    pose = pick_views(chart, 1, seed=seed)[0]
    d = 0.01
    scene = scene_from_chart(chart, (pose.lon_deg - 2 * d, pose.lat_deg - d, pose.lon_deg + 2 * d,
                                     pose.lat_deg + d), 0.0, seed=seed)
    rng = np.random.default_rng(seed)
    err = (rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-1, 1))
    return simulate_photo(folder / f"{chart.stem}_{seed}.jpg", scene, pose, err, params=render, seed=seed)


def _error(result, truth):
    e = np.array(result.corrected_deg) - np.array(truth.angles())
    e[0] = wrap_deg(e[0])
    return np.abs(e).max()


class _Count(BaseObserver):
    def __init__(self):
        self.setups, self.edges, self.iterations, self.results = 0, 0, 0, []

    def on_setup(self, setup):
        self.setups += 1

    def on_edges(self, edge_map, setup):
        self.edges += 1

    def on_iteration(self, iteration, setup):
        self.iterations += 1

    def on_result(self, result):
        self.results.append(result)


@pytest.fixture(scope="module")
def low(tmp_path_factory):
    folder = tmp_path_factory.mktemp("low")
    return [(_photo(folder, need(chart), seed, LOW), need(chart)) for chart, seed in ((WA, 731), (MD, 742))]


@pytest.mark.slow  # 20 MP simulated photos
def test_adapted_edges_correct_a_low_contrast_photo(low):
    for sp, chart in low:
        params = CorrectParams(shore_height_m=0.0)
        fixed = correct(sp.path, chart, dataclasses.replace(
            params, edges=dataclasses.replace(params.edges, fallback_percentile=None)))
        assert fixed.status != "ok"  # the fixed thresholds alone: no answer to use
        seen = _Count()
        r = correct(sp.path, chart, params, observers=[seen])
        assert r.status == "ok", (sp.path, r.warnings)
        assert _error(r, sp.truth) < 0.05
        adapted = [w for w in r.warnings if w.code == "edges_adapted"]
        assert len(adapted) == 1 and "the second answer is kept" in adapted[0].message
        assert r.params.edges.high_percentile == params.edges.fallback_percentile  # the settings it ran with
        low_px, high_px = r.edge_map.canny_thresholds
        assert 0 < low_px < high_px < params.edges.canny_low  # below the fixed ones: that is the point
        # the observers (a recording) see the kept try only, and its result
        assert (seen.setups, seen.edges, seen.iterations) == (1, 1, len(r.iterations))
        assert seen.results == [r]


@pytest.mark.slow
def test_a_photo_of_ordinary_contrast_is_left_as_it_was(tmp_path):
    chart = need(WA)
    sp = _photo(tmp_path, chart, 731, RenderParams())
    params = CorrectParams(shore_height_m=0.0)
    r = correct(sp.path, chart, params)
    off = correct(sp.path, chart, dataclasses.replace(
        params, edges=dataclasses.replace(params.edges, fallback_percentile=None)))
    assert r.status == off.status == "ok"
    assert not any(w.code == "edges_adapted" for w in r.warnings)
    assert r.corrected_deg == off.corrected_deg  # to the bit: the second try never ran
    assert r.edge_map.canny_thresholds == (params.edges.canny_low, params.edges.canny_high)


@dataclasses.dataclass(frozen=True)
class _Fake:  # the fields of a CorrectionResult that the second try reads
    status: str
    match: float | None = None
    warnings: tuple = ()
    timings_s: dict = dataclasses.field(default_factory=dict)
    corrected_deg: tuple | None = (0.0, 0.0, 0.0)
    points: None = None
    edge_map: None = None
    setup: None = None

    @property
    def trust(self):
        return None if self.match is None else type("T", (), {"match_share": self.match})()


@pytest.mark.parametrize("first, second, kept", [
    (_Fake("ok", 0.9), _Fake("ok", 1.0), None),  # no second try
    (_Fake("degenerate", 0.9), _Fake("ok", 1.0), None),  # edges enough: no second try
    (_Fake("failed", warnings=(type("W", (), {"code": "no_edges"})(),), corrected_deg=None),
     _Fake("ok", 1.0), "second"),
    (_Fake("degenerate", 0.1), _Fake("ok", 0.9), "second"),
    (_Fake("degenerate", 0.1), _Fake("ambiguous", 0.9), "first"),  # a flagged second answer is not kept
    (_Fake("failed", warnings=(type("W", (), {"code": "low_match"})(),), corrected_deg=None),
     _Fake("degenerate", 0.9), "first"),
    (_Fake("failed", warnings=(type("W", (), {"code": "no_shoreline"})(),), corrected_deg=None),
     _Fake("ok", 1.0), None),  # not for want of edges
])
def test_which_try_is_kept(monkeypatch, first, second, kept):
    from shoreviz.drone import pipeline
    from shoreviz.status import Status

    first = dataclasses.replace(first, status=Status(first.status))
    second = dataclasses.replace(second, status=Status(second.status))
    runs = []

    def match(photo, setup, params, observers, t_start):
        runs.append(params.edges.high_percentile)
        return first if len(runs) == 1 else second

    monkeypatch.setattr(pipeline, "prepare", lambda *a, **k: None)
    monkeypatch.setattr(pipeline, "_match", match)
    params = CorrectParams(shore_height_m=0.0)
    r = correct("photo.jpg", "chart.000", params)
    if kept is None:
        assert runs == [None] and r is first
        return
    assert runs == [None, params.edges.fallback_percentile]
    assert r.status == (first if kept == "first" else second).status
    assert [w.code for w in r.warnings][-1] == "edges_adapted"
    assert f"the {kept} answer is kept" in r.warnings[-1].message
