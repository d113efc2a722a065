"""Recordings read back with rerun.chunk.RrdReader: one entry per iteration, values equal to the JSON."""

from pathlib import Path

import numpy as np
import pytest
from conftest import undecodable_copy
from rerun.chunk import RrdReader

from shoreviz.cameras import FC6310R, FrameCamera
from shoreviz.drone.pipeline import BaseObserver, CorrectParams, correct
from shoreviz.recording import Recorder
from shoreviz.synthetic import DEMO_GEOID_HEIGHT_M, DEMO_ORIGIN, Pose, demo_scene, simulate_photo, write_geojson

STATS = ("d_min_mean_px", "d_min_std_px", "n_seeking", "n_found", "score")
ANGLES = ("yaw_deg", "pitch_deg", "roll_deg")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    d = tmp_path_factory.mktemp("rec")
    scene, lines = demo_scene()
    chart = d / "demo.geojson"
    write_geojson(chart, lines)
    truth = Pose(DEMO_ORIGIN[0], DEMO_ORIGIN[1], DEMO_GEOID_HEIGHT_M + 100.0, 60.0, -1.0, 2.0)
    sp = simulate_photo(d / "photo.jpg", scene, truth, (1.1, 0.6, -0.7), seed=3)
    path = d / "out" / "photo.rrd"
    rec = Recorder(path)
    result = correct(sp.path, chart, CorrectParams(shore_height_m=DEMO_GEOID_HEIGHT_M, keep_image=True),
                     observers=[rec])
    return path, result


def _series(store, entity, timeline="iteration"):
    times, values = [], []
    for c in store.stream().filter(content=entity, has_timeline=timeline).to_chunks():
        rb = c.to_record_batch()
        times += rb.column(timeline).to_pylist()
        values += [v[0] if isinstance(v, list) else v for v in rb.column("Scalars:scalars").to_pylist()]
    order = np.argsort(times, kind="stable")
    return np.asarray(times)[order], np.asarray(values, dtype=float)[order]


def test_file_complete_and_atomic(recorded):
    path, _ = recorded
    assert path.is_file() and path.stat().st_size > 100_000
    assert not [p for p in path.parent.iterdir() if p.name.endswith(".tmp")]
    reader = RrdReader(path)
    assert reader.blueprints(), "no blueprint in the recording"


def test_per_iteration_values_equal_json(recorded):
    path, result = recorded
    data = result.as_dict()
    store = RrdReader(path).store()
    n = len(data["iterations"])
    for name in STATS:
        t, v = _series(store, f"/stats/{name}")
        assert list(t) == list(range(1, n + 1)), name
        want = [np.nan if it[name] is None else it[name] for it in data["iterations"]]
        assert np.allclose(v, want, rtol=1e-9, equal_nan=True), name
    init = data["initial"]
    for name in ANGLES:
        t, v = _series(store, f"/corrections/{name}")
        assert list(t) == list(range(1, n + 1))
        want = [it[name] - init[name] for it in data["iterations"]]
        if name == "yaw_deg":
            want = [(w + 180) % 360 - 180 for w in want]
        assert np.allclose(v, want, atol=1e-9), name
        # the final correction adds the continuous refinement to the last grid step
        assert v[-1] == pytest.approx(data["correction"][name], abs=2 * data["iterations"][-1]["sigma_deg"])
        if data["refinement"] is not None:
            t2, v2 = _series(store, f"/corrections/refined/{name}")
            assert list(t2) == [n] and v2[0] == pytest.approx(data["correction"][name], abs=1e-9)


def test_all_candidates_recorded(recorded):
    path, result = recorded
    store = RrdReader(path).store()
    t, v = _series(store, "/candidates/score", timeline="candidate")
    total = sum(len(it.candidates) for it in result.iterations)
    assert len(t) == total and list(t) == list(range(total))
    assert np.allclose(v, np.concatenate([it.candidates[:, 3] for it in result.iterations]))


def test_static_layers_present(recorded):
    path, _ = recorded
    store = RrdReader(path).store()
    static = {c.entity_path for c in store.stream().filter(is_static=True).to_chunks()}
    for e in ("/photo", "/photo/edges", "/photo/enc/initial", "/params", "/map/shoreline", "/map/camera",
              "/map/footprint"):
        assert e in static, e
    timed = {c.entity_path for c in store.stream().filter(has_timeline="iteration").to_chunks()}
    for e in ("/photo/enc/best", "/photo/enc/found", "/photo/enc/unfound", "/photo/enc/radius"):
        assert e in timed, e
    logs = [c for c in store.stream().filter(content="/log").to_chunks()]
    assert logs, "no log entries"


def _quarter_camera() -> FrameCamera:
    """The FC6310R at a quarter of its size (same field of view and lens): a fast demo photo."""
    c, s = FC6310R, 4
    return FrameCamera(c.width_px // s, c.height_px // s, c.fx_px / s, c.fy_px / s, c.cx_px / s, c.cy_px / s,
                  c.k1, c.k2, c.p1, c.p2, c.k3)


def _small_demo(d):
    """A quarter-size demo photo (valid metadata and pixels) and its chart."""
    scene, lines = demo_scene()
    chart = d / "demo.geojson"
    write_geojson(chart, lines)
    truth = Pose(DEMO_ORIGIN[0], DEMO_ORIGIN[1], DEMO_GEOID_HEIGHT_M + 100.0, 60.0, -1.0, 2.0)
    sp = simulate_photo(d / "photo.jpg", scene, truth, (1.1, 0.6, -0.7), seed=3, camera=_quarter_camera())
    return Path(sp.path), chart


class _FailAtIteration(BaseObserver):
    """An observer that raises at iteration ``n`` of the search, after the Recorder has logged it,
    and notes which temporary recordings existed at that moment."""

    def __init__(self, folder: Path, n: int = 2):
        self.folder, self.n, self.seen = folder, n, 0
        self.tmp_at_failure: list[str] = []

    def on_iteration(self, it, setup):
        self.seen += 1
        if self.seen == self.n:
            self.tmp_at_failure = [p.name for p in self.folder.glob(".*.tmp")]
            raise RuntimeError("boom in the middle of the search")


def test_failed_run_leaves_no_file(tmp_path):
    """A run that fails in the middle of the search, with the recording open and half written:
    neither the recording nor its temporary file remains."""
    photo, chart = _small_demo(tmp_path)
    out = tmp_path / "out"
    target = out / "x.rrd"
    bomb = _FailAtIteration(out, n=2)
    with pytest.raises(RuntimeError, match="boom"), Recorder(target) as rec:  # as the commands use it
        correct(photo, chart, CorrectParams(shore_height_m=DEMO_GEOID_HEIGHT_M, keep_image=True),
                observers=[rec, bomb])
    assert bomb.seen == 2
    assert len(bomb.tmp_at_failure) == 1, \
        "the recording was not open when the run failed: this test would not test the cleanup"
    assert not target.exists()
    assert not list(out.iterdir()), list(out.iterdir())


def test_undecodable_photo_leaves_no_file(tmp_path):
    """Valid metadata, pixels that do not decode: the recording is opened (setup) before the photo is
    decoded; the PhotoError names the file, and no recording or temporary file remains."""
    from shoreviz.errors import PhotoError

    photo, chart = _small_demo(tmp_path)
    bad = undecodable_copy(photo, tmp_path / "bad.jpg")
    out = tmp_path / "out"
    target = out / "x.rrd"
    opened = []

    class _Watch(BaseObserver):  # after the Recorder's on_setup: the temporary file exists
        def on_setup(self, setup):
            opened.extend(out.glob(".*.tmp"))

    with pytest.raises(PhotoError, match="bad.jpg"), Recorder(target) as rec:
        correct(bad, chart, CorrectParams(shore_height_m=DEMO_GEOID_HEIGHT_M), observers=[rec, _Watch()])
    assert len(opened) == 1, "the recording was not open when the photo failed to decode"
    assert not target.exists()
    assert not list(out.iterdir()), list(out.iterdir())


def test_finished_run_keeps_file(tmp_path):
    """The same use on a run that finishes: the recording is in place and no temporary file remains."""
    photo, chart = _small_demo(tmp_path)
    out = tmp_path / "out"
    target = out / "x.rrd"
    with Recorder(target) as rec:
        result = correct(photo, chart, CorrectParams(shore_height_m=DEMO_GEOID_HEIGHT_M, keep_image=True),
                         observers=[rec])
    assert result.status == "ok"
    assert [p.name for p in out.iterdir()] == ["x.rrd"] and target.stat().st_size > 10_000


def test_structure_widths_recorded(recorded):
    """The demo's two piers: the width each level used, from nominal to estimated, and the final table."""
    path, result = recorded
    data = result.as_dict()
    store = RrdReader(path).store()
    n = len(data["iterations"])
    seen = [s for s in data["structures"] if s["in_view"]]
    assert len(seen) == 2 and all(s["source"] == "photo" for s in seen)
    for s in seen:
        t, v = _series(store, f"/structures/width_m/{s['feature']}")
        assert list(t) == list(range(1, n + 1))
        assert v[0] == s["nominal_width_m"]  # level 1 uses the nominal width
        assert v[-1] == pytest.approx(s["width_m"], abs=0.1)  # the last level's estimate, refined after
    static = {c.entity_path for c in store.stream().filter(is_static=True).to_chunks()}
    assert "/structures" in static


def _photo_blob(path) -> bytes:
    chunks = RrdReader(path).store().stream().filter(content="/photo").to_chunks()
    assert chunks, "no /photo in the recording"
    rb = chunks[0].to_record_batch()
    col = [c for c in rb.schema.names if c.endswith(":blob")][0]
    blob = rb.column(col).to_pylist()[0]
    return bytes(blob[0] if isinstance(blob, list) and blob and not isinstance(blob[0], int) else blob)


def test_photo_is_the_file_itself(recorded):
    """The default method finds edges in the photo's own pixels: the recording holds the file's
    bytes (colour, full resolution, nothing decoded or encoded)."""
    path, result = recorded
    assert _photo_blob(path) == open(result.setup.photo, "rb").read()


def test_undistorted_photo_is_encoded_in_colour(recorded, tmp_path):
    """With --undistort the picture under the overlays must be the undistorted one: a colour
    JPEG of the photo's size made from the file (in a background thread), not the file."""
    import cv2

    from shoreviz.matcher.edges import EdgeParams

    _, first = recorded
    path = tmp_path / "und.rrd"
    correct(first.setup.photo, first.setup.chart, CorrectParams(shore_height_m=DEMO_GEOID_HEIGHT_M,
                                                                edges=EdgeParams(undistort=True)),
            observers=[Recorder(path)])
    blob = _photo_blob(path)
    assert blob != open(first.setup.photo, "rb").read()
    img = cv2.imdecode(np.frombuffer(blob, np.uint8), cv2.IMREAD_UNCHANGED)
    cam = first.setup.camera
    assert img.shape == (cam.height_px, cam.width_px, 3)
    chroma = img.max(axis=2).astype(int) - img.min(axis=2)
    assert np.median(chroma) >= 8  # the simulated photo's tint survives: not a grey copy


def test_log_rows_are_timed(recorded):
    """No static row on /log: a static row would hide every timed one in the viewer's log view."""
    path, _ = recorded
    store = RrdReader(path).store()
    assert not store.stream().filter(content="/log", is_static=True).to_chunks()
    assert store.stream().filter(content="/log", has_timeline="iteration").to_chunks()
