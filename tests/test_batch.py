"""``shoreviz batch`` as a user runs it: a flight over the two shared charts, in one chart folder.

12 simulated photos (the simulator's defaults: the paper's 5472 x 3648 distorted camera,
clutter, INS errors up to 2 deg) over US5MD1MC and US5WA22M, and three photos that cannot
be corrected (outside every chart, not a JPEG, truncated). Rendered once for the module, in
two processes.
"""

import json
import multiprocessing
import signal
import subprocess
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import cv2
import numpy as np
import pytest
from conftest import ENC, MD, WA, need

from shoreviz.drone.batch import COLUMNS, summary_row
from shoreviz.geo.frames import wrap_deg
from shoreviz.synthetic import insert_xmp, pick_views, simulate_flight_photo

N_PER_CHART = 6


def _small_photo(path, lat, lon, alt=100.0):
    ok, buf = cv2.imencode(".jpg", np.full((300, 400, 3), 90, np.uint8))
    path.write_bytes(insert_xmp(buf.tobytes(), {
        "GpsLatitude": f"{lat:+.8f}", "GpsLongtitude": f"{lon:+.8f}", "AbsoluteAltitude": f"{alt:+.2f}",
        "GimbalYawDegree": "+10.0", "GimbalPitchDegree": "-90.0", "GimbalRollDegree": "+0.0",
        "DewarpData": "2020-01-01;300,300,0,0,0,0,0,0,0", "DewarpFlag": "0"}))
    return path


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    root = tmp_path_factory.mktemp("flight")
    photos, bad = root / "photos", root / "bad"
    photos.mkdir()
    bad.mkdir()
    rng = np.random.default_rng(6)
    jobs = []
    for chart, seed in ((need(MD), 61), (need(WA), 62)):
        poses = pick_views(chart, N_PER_CHART, seed=seed)
        assert len(poses) == N_PER_CHART
        for i, pose in enumerate(poses):
            err = (rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-1, 1))
            jobs.append((chart, pose, err, photos / f"{chart.stem}_{i:02d}.jpg", seed + i))
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        truth = dict(zip((j[3].name for j in jobs), pool.map(simulate_flight_photo, jobs), strict=True))
    _small_photo(bad / "far.jpg", 10.0, 10.0)  # outside every chart
    (bad / "notes.jpg").write_text("not a photo")
    data = (photos / jobs[0][3].name).read_bytes()
    (bad / "truncated.jpg").write_bytes(data[: len(data) // 3])
    return root, photos, bad, truth


def batch(*args, **kw):
    return subprocess.run([sys.executable, "-m", "shoreviz", "batch", *map(str, args)], capture_output=True,
                          text=True, timeout=600, **kw)


def _charts():
    need(MD), need(WA)
    return ENC  # the folder holding both cells (and the updates of US5WA22M)


@pytest.fixture(scope="module")
def first_run(flight):
    root, photos, bad, _ = flight
    out = root / "out"
    p = batch(photos, bad, "--charts", _charts(), "--out", out, "--jobs", "2", "--shore-height", "0")
    assert p.returncode == 0, p.stderr
    return out, p


def _results(out):
    return {f.stem: json.loads(f.read_text()) for f in sorted((out / "results").glob("*.json"))}


def _summary_rows(out):
    import csv

    with open(out / "summary.csv", newline="") as f:
        return list(csv.DictReader(f))


def _as_csv_row(row):
    return {k: "" if row[k] is None else str(row[k]) for k in COLUMNS}


@pytest.mark.slow  # uses the 20 MP flight
def test_each_photo_picks_its_cell_and_is_corrected(flight, first_run):
    _, _, _, truth = flight
    out, p = first_run
    results = _results(out)
    errors = []
    for name, angles in truth.items():
        r = results[Path(name).stem]
        assert Path(r["chart"]).name == name.split("_")[0] + ".000", (name, r["chart"])
        assert r["status"] in ("ok", "degenerate", "ambiguous"), (name, r["warnings"])  # a correction computed
        assert (out / "recordings" / f"{Path(name).stem}.rrd").stat().st_size > 0
        e = np.array([r["corrected"][a] for a in ("yaw_deg", "pitch_deg", "roll_deg")]) - np.array(angles)
        e[0] = wrap_deg(e[0])
        errors.append(np.abs(e).max())
    assert np.mean(np.array(errors) < 0.05) >= 11 / 12, errors
    assert "US5MD1MC.000 (band 5, 1:12,000)" in p.stdout and "US5WA22M.000 (band 5, 1:15,000)" in p.stdout


@pytest.mark.slow  # uses the 20 MP flight
def test_bad_photos_get_statuses_not_a_crash(first_run):
    out, p = first_run
    results = _results(out)
    assert results["far"]["status"] == "no_chart"
    assert "no chart cell covers" in results["far"]["warnings"][0]["message"]
    for stem, words in (("notes", "not a JPEG"), ("truncated", "truncated")):
        assert results[stem]["status"] == "error"
        assert stem in results[stem]["warnings"][0]["message"] and words in results[stem]["warnings"][0]["message"]
        assert not (out / "recordings" / f"{stem}.rrd").exists()
    assert "Traceback" not in p.stderr + p.stdout


@pytest.mark.slow  # uses the 20 MP flight
def test_summary_matches_the_results(flight, first_run):
    out, _ = first_run
    results = _results(out)
    rows = _summary_rows(out)
    assert len(rows) == len(results) == 15
    by_file = {Path(r["file"]).stem: r for r in rows}
    for stem, data in results.items():
        assert by_file[stem] == _as_csv_row(summary_row(data))
    s = json.loads((out / "summary.json").read_text())
    counts = Counter(d["status"] for d in results.values())
    assert s["counts"] == dict(counts)
    assert s["n_photos"] == s["n_results"] == 15 and s["n_pending"] == 0
    assert s["success_rate"] == pytest.approx((counts["ok"] + counts["degenerate"]) / 15)
    assert s["timing"]["this_run"]["photos_run"] == 15 and s["timing"]["this_run"]["jobs"] == 2
    assert s["timing"]["photo_s_total"] == pytest.approx(sum(d["timings_s"]["total"] for d in results.values()),
                                                         abs=0.01)


@pytest.mark.slow  # uses the 20 MP flight
def test_second_run_skips_the_done_photos(flight, first_run):
    root, photos, bad, _ = flight
    out, _ = first_run
    before = {f: f.stat().st_mtime_ns for f in out.rglob("*") if f.is_file() and f.parent.name != out.name}
    p = batch(photos, bad, "--charts", _charts(), "--out", out, "--jobs", "2", "--shore-height", "0")
    assert p.returncode == 0, p.stderr
    s = json.loads((out / "summary.json").read_text())
    # the 12 corrected photos are skipped; the three bad ones cost nothing and are tried again
    assert s["timing"]["this_run"]["photos_skipped"] == 12 and s["timing"]["this_run"]["photos_run"] == 3
    for f, t in before.items():
        if f.stem not in ("far", "notes", "truncated"):
            assert f.stat().st_mtime_ns == t, f
    assert len(_summary_rows(out)) == 15


@pytest.mark.slow  # uses the 20 MP flight
def test_other_options_do_not_mix_with_the_results(flight, first_run):
    root, photos, bad, _ = flight
    out, _ = first_run
    p = batch(photos, "--charts", _charts(), "--out", out, "--shore-height", "1.5")
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert "batch.json" in p.stderr and "shore_height_m 0.0 -> 1.5" in p.stderr


def _temporary(out):
    from shoreviz.io import LOCK_NAME  # the folder's run lock stays (empty): not a temporary file

    return [f for f in out.rglob("*") if f.name != LOCK_NAME and (f.name.startswith(".") or f.suffix == ".tmp")]


@pytest.mark.slow  # uses the 20 MP flight
def test_sigint_leaves_complete_files_and_resumes(flight, first_run):
    root, photos, _, _ = flight
    out = root / "interrupted"
    # 8 photos: when 3 or 4 results are seen, at most the 2 running ones are added after SIGINT
    subset = sorted(photos.glob("*.jpg"))[:8]
    args = [sys.executable, "-m", "shoreviz", "batch", *map(str, subset), "--charts", str(_charts()),
            "--out", str(out), "--jobs", "2", "--shore-height", "0"]
    # SIGINT as from a terminal (a background job may inherit it ignored: restore the default)
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 300
    while len(list((out / "results").glob("*.json"))) < 3 and time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    assert not _temporary(out)
    done = _results(out)
    assert 3 <= len(done) < len(subset)
    for stem, data in done.items():
        assert data["status"] in ("ok", "degenerate", "ambiguous", "no_shoreline", "failed")
        assert (out / "recordings" / f"{stem}.rrd").is_file()
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted"] and s["n_results"] == len(done) and s["n_pending"] == len(subset) - len(done)

    p = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["n_results"] == len(subset) and s["timing"]["this_run"]["photos_skipped"] == len(done)
    assert not _temporary(out)
    first = _results(first_run[0])
    for stem, data in _results(out).items():
        assert data["corrected"] == first[stem]["corrected"], stem  # resumed or not, the same answer


@pytest.mark.slow  # uses the 20 MP flight
def test_dask_local_cluster_gives_the_same_summary(flight, first_run, tmp_path):
    from dask import distributed  # the test command installs the extra
    root, photos, bad, _ = flight
    out = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        p = batch(photos, bad, "--charts", _charts(), "--out", out, "--shore-height", "0", "--no-recording",
                  "--executor", "dask", "--scheduler", cluster.scheduler_address)
    assert p.returncode == 0, p.stderr
    assert not (out / "recordings").exists()

    def comparable(folder):
        return {r["file"]: {k: v for k, v in r.items() if k != "seconds"} for r in _summary_rows(folder)}

    assert len(comparable(out)) == 15
    assert comparable(out) == comparable(first_run[0])
    s, s0 = (json.loads((o / "summary.json").read_text()) for o in (out, first_run[0]))
    assert s["counts"] == s0["counts"] and s["timing"]["this_run"]["executor"] == "dask"


@pytest.mark.parametrize("case", ["no cells", "no photos", "dask without scheduler", "bad jobs"])
def test_bad_batch_input_is_one_line_exit_2(tmp_path, case):
    photo = _small_photo(tmp_path / "a.jpg", 38.95, -76.48)
    empty = tmp_path / "charts"
    empty.mkdir()
    (empty / "readme.txt").write_text("no cells here")
    args = {"no cells": (photo, "--charts", empty),
            "no photos": (tmp_path / "missing", "--charts", _charts()),
            "dask without scheduler": (photo, "--charts", _charts(), "--executor", "dask"),
            "bad jobs": (photo, "--charts", _charts(), "--jobs", "0")}[case]
    p = batch(*args, "--out", tmp_path / "out", "--shore-height", "0")
    assert p.returncode == 2, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert "Traceback" not in p.stderr and lines[0].startswith("shoreviz: error:")
    word = {"no cells": "no S-57 cells", "no photos": "missing", "dask without scheduler": "--scheduler",
            "bad jobs": "--jobs"}[case]
    assert word in p.stderr
    if case == "no cells":
        assert str(empty) in p.stderr


def test_bad_photos_alone_get_statuses_and_a_summary(tmp_path):
    """The fast tier's batch run: only photos that cannot be corrected (no 20 MP rendering), each with its
    status and message, no recording, and a summary that matches the results."""
    bad = tmp_path / "bad"
    bad.mkdir()
    _small_photo(bad / "far.jpg", 10.0, 10.0)  # outside every chart
    (bad / "notes.jpg").write_text("not a photo")
    data = _small_photo(tmp_path / "inside.jpg", 38.97, -76.48).read_bytes()  # inside US5MD1MC
    (bad / "truncated.jpg").write_bytes(data[: len(data) // 3])
    out = tmp_path / "out"
    p = batch(bad, "--charts", _charts(), "--out", out, "--shore-height", "0")
    assert p.returncode == 0, p.stderr
    assert "Traceback" not in p.stderr + p.stdout
    results = _results(out)
    assert set(results) == {"far", "notes", "truncated"}
    assert results["far"]["status"] == "no_chart"
    assert "no chart cell covers" in results["far"]["warnings"][0]["message"]
    for stem, words in (("notes", "not a JPEG"), ("truncated", "truncated")):
        assert results[stem]["status"] == "error"
        assert stem in results[stem]["warnings"][0]["message"] and words in results[stem]["warnings"][0]["message"]
        assert not (out / "recordings" / f"{stem}.rrd").exists()
    rows = _summary_rows(out)
    assert len(rows) == 3
    by_file = {Path(r["file"]).stem: r for r in rows}
    for stem, d in results.items():
        assert by_file[stem] == _as_csv_row(summary_row(d))
    s = json.loads((out / "summary.json").read_text())
    assert s["counts"] == {"no_chart": 1, "error": 2} and s["n_photos"] == s["n_results"] == 3
    assert s["success_rate"] == 0.0 and s["n_pending"] == 0


def test_a_rerun_on_some_photos_summarises_every_result_in_the_folder(tmp_path):
    """Adding (or redoing) photos into a flight's folder: the summary is of the folder's results, not of this run."""
    from shoreviz.drone.batch import BatchOptions, run_batch
    from shoreviz.drone.params import CorrectParams

    need(MD)
    photos = tmp_path / "photos"
    photos.mkdir()
    for i in range(4):
        _small_photo(photos / f"g{i}.jpg", 38.97 + 0.001 * i, -76.48)
    opts = BatchOptions(charts=str(_charts()), out_dir=str(tmp_path / "out"), record=False,
                        params=CorrectParams(shore_height_m=0.0))
    first = run_batch([photos], opts)
    assert first.summary["n_photos"] == first.summary["n_results"] == 4
    again = run_batch([photos / "g2.jpg"], opts)
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s == again.summary
    assert s["n_photos"] == s["n_results"] == 4 and s["n_pending"] == 0 and sum(s["counts"].values()) == 4
    assert s["n_photos_this_run"] == 1 and s["n_earlier_results"] == 3
    assert s["timing"]["this_run"]["photos_skipped"] == 1
    rows = _summary_rows(tmp_path / "out")
    assert [Path(r["file"]).name for r in rows] == ["g2.jpg", "g0.jpg", "g1.jpg", "g3.jpg"]
    assert {Path(r["file"]).name: r for r in rows} == {Path(r["file"]).name: _as_csv_row(r) for r in first.rows}
