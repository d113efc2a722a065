"""Harbour scenes on the real shared charts: piers charted as lines, realistic widths, boats alongside.

Each view holds at least two line-charted structures standing out into the water; the
simulator draws them at widths drawn within 1.5-10 m by CATSLC (not the matcher's nominal
widths) with boats moored 0.3-1.5 m alongside, clutter on, INS errors up to 2/1/1 deg.
"""

import numpy as np
import pytest
from conftest import MD, WA, need

from shoreviz.drone.pipeline import CorrectParams, correct
from shoreviz.drone.structures import WidthParams
from shoreviz.geo.frames import wrap_deg
from shoreviz.synthetic import pick_views, simulate_chart_views, structures_in_view

pytestmark = pytest.mark.slow  # harbour scenes rendered at 20 MP over both charts

N_PER_CHART = 10


@pytest.fixture(scope="module")
def harbour_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("harbour")
    rows = []
    for chart, seed in ((need(MD), 3101), (need(WA), 3202)):
        poses = pick_views(chart, N_PER_CHART, seed=seed, min_structures=2)
        for sp, scene in simulate_chart_views(chart, poses, out, seed=seed):
            r = correct(sp.path, chart, CorrectParams(shore_height_m=sp.shore_height_m))
            rows.append((sp, scene, r))
    return rows


def test_enough_harbour_scenes(harbour_results):
    assert len(harbour_results) >= 20
    for sp, scene, _ in harbour_results:
        truth = structures_in_view(scene, sp.truth, min_in_view=0.3)
        assert len(truth) >= 2, sp.path  # at least two piers or breakwaters in view


def test_harbour_angles_within_005_deg(harbour_results):
    errs = []
    for sp, _, r in harbour_results:
        assert r.corrected_deg is not None, (sp.path, r.warnings)
        e = np.array(r.corrected_deg) - sp.truth.angles()
        e[0] = float(wrap_deg(e[0]))
        errs.append(np.abs(e))
    errs = np.array(errs)
    good = np.all(errs < 0.05, axis=1)
    print("harbour: within 0.05 deg", good.sum(), "/", len(good), "max errors", errs.max(axis=0))
    assert good.mean() >= 0.95, errs


def test_harbour_widths_within_half_a_metre(harbour_results):
    err, sources = [], []
    for sp, scene, r in harbour_results:
        truth = structures_in_view(scene, sp.truth)
        for w in r.structures:
            w_true, whole = truth.get(w.name, (None, False))
            if whole:
                err.append(abs(w.width_m - w_true))
                sources.append(w.source)
    err = np.array(err)
    print("harbour: widths within 0.5 m", np.sum(err <= 0.5), "/", len(err), "sources", set(sources))
    assert len(err) >= 20
    assert np.mean(err <= 0.5) >= 0.9


def test_json_reports_widths_and_sources(harbour_results):
    _, _, r = harbour_results[0]
    d = r.as_dict()
    assert d["structures"], "a harbour view models its structures"
    assert any(s["source"] == "photo" for s in d["structures"])
    for s in d["structures"]:
        assert s["source"] in ("chart", "photo", "nominal")
        if s["source"] == "photo":  # an accepted estimate: both sides found
            assert s["support"] >= WidthParams().min_support and s["in_view"] > 0
        elif s["source"] == "nominal":
            assert s["width_m"] == s["nominal_width_m"]
