"""The paper's Table 3 statistics on a hand-computed example."""

import csv
import io
import json
import subprocess
import sys

import pytest

from shoreviz.drone.evaluate import difference_stats, evaluate
from shoreviz.errors import InputError

REFS = {"a.jpg": (10.0, 0.0, 0.0), "b.jpg": (-179.95, 1.0, -1.0), "c.jpg": (50.0, -0.5, 0.5),
        "d.jpg": (0.0, 0.0, 0.0), "e.jpg": (0.0, 0.0, 0.0), "nothing.jpg": (0.0, 0.0, 0.0)}
RESULTS = {  # photo: (status, initial, corrected)
    "a.jpg": ("ok", (11.0, 0.5, -0.2), (10.02, -0.01, 0.03)),
    "b.jpg": ("ok", (179.0, 0.0, -0.5), (179.99, 1.04, -1.02)),  # yaw across +-180
    "c.jpg": ("ok", (49.0, 0.0, 0.0), (50.05, -0.45, 0.47)),
    "d.jpg": ("degenerate", (1.0, 1.0, 1.0), (1.5, -1.6, 0.7)),  # slid along a straight quay
    "e.jpg": ("failed", (1.0, 1.0, 1.0), None),
    "other.jpg": ("ok", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),  # no reference
}

# Differences d = angle - reference over a, b, c (status ok); std with n - 1 = 2:
#   yaw corrected:   0.02, 179.99 - (-179.95) - 360 = -0.06, 0.05 -> mean 0.01/3
#                    std = sqrt((0.01667^2 + 0.06333^2 + 0.04667^2) / 2) = 0.056862
#   yaw source:      1, 179 + 179.95 - 360 = -1.05, -1 -> mean -0.35, std sqrt((1.35^2+0.7^2+0.65^2)/2) = 1.169402
#   pitch corrected: -0.01, 0.04, 0.05 -> mean 0.026667, std 0.032146
#   pitch source:    0.5, -1, 0.5 -> mean 0, std sqrt(0.75) = 0.866025
#   roll corrected:  0.03, -0.02, -0.03 -> mean -0.006667, std 0.032146
#   roll source:     -0.2, 0.5, -0.5 -> mean -0.066667, std sqrt(0.526667 / 2) = 0.513160
EXPECTED = {  # (angle, kind): (min |d|, max |d|, mean d, std d)
    ("yaw_deg", "corrected"): (0.02, 0.06, 0.003333, 0.056862),
    ("yaw_deg", "source"): (1.0, 1.05, -0.35, 1.169402),
    ("pitch_deg", "corrected"): (0.01, 0.05, 0.026667, 0.032146),
    ("pitch_deg", "source"): (0.5, 1.0, 0.0, 0.866025),
    ("roll_deg", "corrected"): (0.02, 0.03, -0.006667, 0.032146),
    ("roll_deg", "source"): (0.2, 0.5, -0.066667, 0.513160),
}


def _angles(a):
    return None if a is None else dict(zip(("yaw_deg", "pitch_deg", "roll_deg"), a, strict=True))


@pytest.fixture
def example(tmp_path):
    results = tmp_path / "out"
    (results / "results").mkdir(parents=True)
    for name, (status, initial, corrected) in RESULTS.items():
        data = {"photo": f"/flight/{name}", "status": status, "initial": _angles(initial),
                "corrected": _angles(corrected)}
        (results / "results" / f"{name[:-4]}.json").write_text(json.dumps(data))
    (results / "summary.json").write_text(json.dumps({"n_photos": 6, "counts": {"ok": 4}}))  # not a result
    refs = tmp_path / "refs.csv"
    rows = "".join(f"{n},{y},{p},{r}\n" for n, (y, p, r) in REFS.items())
    refs.write_text("photo,yaw_deg,pitch_deg,roll_deg\n" + rows)
    return results, refs


def test_table3_statistics_by_hand(example):
    ev = evaluate(*example)
    got = {(s.angle, s.kind): (s.min_abs_deg, s.max_abs_deg, s.mean_deg, s.std_deg) for s in ev.stats}
    assert got.keys() == EXPECTED.keys()
    for key, values in EXPECTED.items():
        assert got[key] == pytest.approx(values, abs=1e-6), key
    assert all(s.n == 3 for s in ev.stats)
    assert ev.n_joined == 5 and ev.n_selected == 3 and ev.n_within == 3  # of the ok ones a, b, c, all within
    both = evaluate(*example, statuses=("ok", "degenerate", "failed"))  # d is off, e has no correction
    assert both.n_joined == 5 and both.n_selected == 5 and both.n_within == 3
    assert ev.no_result == ("nothing.jpg",) and ev.n_unreferenced == 1


def test_statuses_select_the_photos(example):
    ev = evaluate(*example, statuses=("ok", "degenerate"))
    yaw = next(s for s in ev.stats if s.angle == "yaw_deg" and s.kind == "corrected")
    assert yaw.n == 4 and yaw.max_abs_deg == pytest.approx(1.5)


def test_difference_stats_edge_cases():
    assert difference_stats([]) == (None, None, None, None)
    assert difference_stats([-0.3]) == (pytest.approx(0.3), pytest.approx(0.3), pytest.approx(-0.3), None)


def test_cli_prints_the_table_and_writes_csv(example):
    results, refs = example
    p = subprocess.run([sys.executable, "-m", "shoreviz", "evaluate", str(results), "--reference", str(refs)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "yaw (corrected)" in p.stdout and "0.0569" in p.stdout and "nothing.jpg" in p.stdout
    assert "corrected within 0.1 deg: 3 of 3 with status ok" in " ".join(p.stdout.split())
    rows = list(csv.DictReader(io.StringIO((results / "evaluation.csv").read_text())))
    yaw = next(r for r in rows if r["angle"] == "yaw_deg" and r["kind"] == "corrected")
    assert float(yaw["std_deg"]) == pytest.approx(0.056862, abs=1e-6) and yaw["n"] == "3"
    p = subprocess.run([sys.executable, "-m", "shoreviz", "evaluate", str(results), "--reference", str(refs),
                        "--csv", "-"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stdout.startswith("angle,kind,n,min_abs_deg,max_abs_deg,mean_deg,std_deg\n")


def test_bad_inputs(example, tmp_path):
    results, refs = example
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match="no result files"):
        evaluate(empty, refs)
    with pytest.raises(InputError, match="cannot read"):
        evaluate(results, tmp_path / "missing.csv")
    p = subprocess.run([sys.executable, "-m", "shoreviz", "evaluate", str(empty), "--reference", str(refs)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr and str(empty) in p.stderr


def test_recording_of_the_differences(example, tmp_path):
    import numpy as np
    from rerun.chunk import RrdReader

    from shoreviz.recording import record_evaluation

    ev = evaluate(*example)
    path = tmp_path / "rec" / "evaluation.rrd"
    record_evaluation(path, ev)
    assert path.is_file() and not list(path.parent.glob(".*.tmp"))
    store = RrdReader(path).store()
    photos = [p for p in ev.photos if p["source"] and p["corrected"]]
    for kind in ("source", "corrected"):
        chunks = list(store.stream().filter(content=f"/differences/{kind}/yaw_deg", has_timeline="photo").to_chunks())
        vals = [v[0] for c in chunks for v in c.to_record_batch().column("Scalars:scalars").to_pylist()]
        assert np.allclose(vals, [p[kind]["yaw_deg"] for p in photos])
    static = {c.entity_path for c in store.stream().filter(is_static=True).to_chunks()}
    assert "/evaluation" in static
