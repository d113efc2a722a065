"""Faults a long run meets (issue 22): a full disk, orphaned temporary files, the umask, two runs
on one output folder, a SIGKILL.

The fast tests use tiny grey photos inside US5MD1MC (no shoreline in view: each costs a fraction
of a second, and still gets a result and a recording). The slow ones use ten 1368 x 912 photos
rendered from the chart (the paper's camera at a quarter of its resolution), once per module.
"""

from __future__ import annotations

import errno
import json
import os
import re
import signal
import stat
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest
from conftest import ENC, MD, WA, need
from test_batch import _small_photo

from shoreviz.drone.batch import BatchOptions, run_batch
from shoreviz.drone.params import CorrectParams
from shoreviz.errors import FolderBusyError, OutputError
from shoreviz.io import (
    LOCK_NAME,
    STALE_AFTER_S,
    AtomicFile,
    atomic_write_bytes,
    host_name,
    is_orphan,
    remove_orphans,
    run_lock,
)

N = 10


def _cli(*args, timeout=600, **kw):
    return subprocess.run([sys.executable, "-m", "shoreviz", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, **kw)


def _temporary(out: Path) -> list[Path]:
    return [f for f in out.rglob("*") if f.suffix == ".tmp"]


def _results(out: Path) -> dict:
    return {f.stem: json.loads(f.read_text()) for f in sorted((out / "results").glob("*.json"))}


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("shoreviz: error:") and "Traceback" not in err, err
    return lines[0]


@pytest.fixture
def grey(tmp_path):
    """Ten tiny photos inside US5MD1MC (statuses no_shoreline / failed, each with a recording)."""
    need(MD)
    folder = tmp_path / "grey"
    folder.mkdir()
    for i in range(N):
        _small_photo(folder / f"g{i:02d}.jpg", 38.97 + 0.001 * i, -76.48)
    return folder


def _opts(out, **kw):
    return BatchOptions(charts=str(ENC), out_dir=str(out), params=CorrectParams(shore_height_m=0.0, keep_image=True),
                        **kw)


# --------------------------------------------------------------------------- permissions
def test_outputs_get_the_umask_permissions(tmp_path, grey):
    old = os.umask(0o022)
    try:
        atomic_write_bytes(tmp_path / "new.json", b"{}")
        kept = tmp_path / "private.json"
        kept.write_bytes(b"old")
        kept.chmod(0o600)
        atomic_write_bytes(kept, b"new")  # replacing a file keeps its mode, as a normal write does
        out = tmp_path / "out"
        run_batch([grey], _opts(out))
        os.umask(0o077)
        atomic_write_bytes(tmp_path / "strict.json", b"{}")
    finally:
        os.umask(old)
    mode = lambda p: stat.S_IMODE(p.stat().st_mode)  # noqa: E731
    assert mode(tmp_path / "new.json") == 0o644
    assert mode(kept) == 0o600 and kept.read_bytes() == b"new"
    assert mode(tmp_path / "strict.json") == 0o600
    files = [out / "summary.json", out / "summary.csv", out / "batch.json", *(out / "results").iterdir(),
             *(out / "recordings").iterdir()]
    assert len(files) == 3 + 2 * N
    assert {p.name: mode(p) for p in files} == {p.name: 0o644 for p in files}


# --------------------------------------------------------------------------- full disk (patched write)
def _failing_write(monkeypatch, folder: str, after: int, code: int = errno.ENOSPC):
    """os.write fails with ``code`` on the temporary files of ``<out>/<folder>/`` once ``after`` of
    them have been written (the kernel's answer on a full disk)."""
    real = os.write
    seen: set[str] = set()

    def write(fd, data):
        try:
            target = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            return real(fd, data)
        if Path(target).parent.name == folder and target.endswith(".tmp"):
            seen.add(target)
            if len(seen) > after:
                raise OSError(code, os.strerror(code))
        return real(fd, data)

    if not Path("/proc/self/fd").is_dir():
        pytest.skip("needs /proc to tell the files apart")
    monkeypatch.setattr(os, "write", write)


@pytest.mark.parametrize("folder", ["recordings", "results"])
def test_full_disk_stops_cleanly_and_resumes(tmp_path, grey, monkeypatch, folder):
    out = tmp_path / "out"
    with monkeypatch.context() as m:
        _failing_write(m, folder, after=3)
        with pytest.raises(OutputError) as e:
            run_batch([grey], _opts(out))
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{out / folder}: cannot write g03.") and "no space left on device" in msg
    assert "3 of 10 photos done" in msg and "run the same command again" in msg
    assert not _temporary(out), _temporary(out)
    done = _results(out)
    assert sorted(done) == ["g00", "g01", "g02"]  # the finished ones intact, the failing one absent
    # the recording is written before the result: a result is the proof that a photo is done
    recorded = sorted(p.stem for p in (out / "recordings").iterdir())
    assert recorded == sorted(done) + (["g03"] if folder == "results" else [])
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted"] and s["n_results"] == 3 and s["n_pending"] == N - 3

    report = run_batch([grey], _opts(out))  # space again: the rest is done, the first three skipped
    assert report.summary["n_results"] == N and report.summary["timing"]["this_run"]["photos_skipped"] == 3
    assert not _temporary(out)
    assert {k: v["status"] for k, v in _results(out).items() if k in done} == {k: v["status"] for k, v in done.items()}


@pytest.mark.parametrize("code, words", [(errno.EDQUOT, "disk quota exceeded"), (errno.EROFS, "read-only file system")])
def test_quota_and_read_only_are_named(tmp_path, monkeypatch, code, words):
    with monkeypatch.context() as m:
        _failing_write(m, "deep", after=0, code=code)
        with pytest.raises(OutputError, match=f"^{re.escape(str(tmp_path / 'deep'))}: cannot write x.json: {words}$"):
            atomic_write_bytes(tmp_path / "deep" / "x.json", b"{}" * 1000)
    assert not list((tmp_path / "deep").iterdir())


def test_unwritable_folder_is_one_line_exit_5(tmp_path, grey):
    """The command line: an output folder that cannot be created (a file is in the way) is one line
    naming it, exit code 5."""
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "results").write_text("in the way")
    p = _cli("batch", grey, "--charts", ENC, "--out", tmp_path / "out", "--shore-height", "0")
    assert p.returncode == 5, p.stderr
    line = _one_line(p.stderr)
    assert str(tmp_path / "out") in line and "cannot write" in line


def _tmpfs(path: Path, size: str):
    path.mkdir()
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True)
    if p.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {p.stderr.decode().strip()}")


# --------------------------------------------------------------------------- orphaned temporary files
def _dead_writer(folder: Path, name: str) -> Path:
    """A temporary file left by a writer killed half-way (a real process, SIGKILLed while writing)."""
    code = ("import os, signal, sys; from shoreviz.io import AtomicFile; f = AtomicFile(sys.argv[1]); "
            "f.write(b'half'); print(f.tmp, flush=True); os.kill(os.getpid(), signal.SIGKILL)")
    p = subprocess.run([sys.executable, "-c", code, str(folder / name)], capture_output=True, text=True)
    assert p.returncode == -signal.SIGKILL
    tmp = Path(p.stdout.strip())
    assert tmp.is_file()
    return tmp


def test_orphans_are_removed_and_live_files_kept(tmp_path):
    dead = _dead_writer(tmp_path, "a.json")
    live = AtomicFile(tmp_path / "b.json")  # this process is writing it
    other_host = tmp_path / ".c.json.shoreviz-elsewhere-1-0123abcd.tmp"
    old_other_host = tmp_path / ".d.json.shoreviz-elsewhere-1-0123abcd.tmp"
    legacy_old, legacy_new = tmp_path / ".e.rrd.1a2b3c4d.tmp", tmp_path / ".f.json.abc_1234.tmp"
    not_ours = tmp_path / ".notes.tmp"
    for p in (other_host, old_other_host, legacy_old, legacy_new, not_ours):
        p.write_bytes(b"x")
    t = time.time() - STALE_AFTER_S - 60
    for p in (old_other_host, legacy_old, not_ours):
        os.utime(p, (t, t))
    assert host_name() != "elsewhere"
    removed = remove_orphans(tmp_path)
    assert sorted(removed) == sorted([dead, old_other_host, legacy_old])
    assert all(p.exists() for p in (live.tmp, other_host, legacy_new, not_ours))
    assert not is_orphan(live.tmp)
    live.write(b"{}")
    live.commit()
    assert (tmp_path / "b.json").read_bytes() == b"{}"


def test_batch_removes_earlier_orphans(tmp_path, grey):
    out = tmp_path / "out"
    (out / "results").mkdir(parents=True)
    orphans = [_dead_writer(out / "results", "g00.json"), _dead_writer(out / "recordings", "g00.rrd")]
    p = _cli("batch", grey, "--charts", ENC, "--out", out, "--shore-height", "0")
    assert p.returncode == 0, p.stderr
    assert "removed 2 temporary files left by interrupted runs" in p.stdout
    assert not any(o.exists() for o in orphans) and not _temporary(out)
    assert len(_results(out)) == N


# --------------------------------------------------------------------------- two runs on one folder
def test_second_run_is_refused_naming_the_first(tmp_path, grey):
    out = tmp_path / "out"
    with run_lock(out, "shoreviz batch (the test)"):
        p = _cli("batch", grey, "--charts", ENC, "--out", out, "--shore-height", "0")
        with pytest.raises(FolderBusyError, match=f"pid {os.getpid()} on {host_name()}"):
            run_batch([grey], _opts(out))
    assert p.returncode == 6, p.stderr
    line = _one_line(p.stderr)
    assert f"{out}: in use by shoreviz batch (the test) (pid {os.getpid()} on {host_name()}, since " in line
    assert "--wait" in line
    assert not (out / "results").exists()  # nothing was done
    assert not (out / LOCK_NAME).exists()  # released: removed


def test_waiting_run_starts_when_the_first_ends(tmp_path, grey):
    out = tmp_path / "out"
    with run_lock(out, "shoreviz batch (the test)"):
        proc = subprocess.Popen([sys.executable, "-m", "shoreviz", "batch", str(grey), "--charts", str(ENC), "--out",
                                 str(out), "--shore-height", "0", "--wait"], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        first = proc.stdout.readline()  # printed (and flushed) before it waits
        assert f"in use by shoreviz batch (the test) (pid {os.getpid()}" in first and "waiting" in first, first
        time.sleep(1)
        assert proc.poll() is None and not (out / "results").exists()  # waiting, nothing done
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert "10 photos" in stdout
    assert len(_results(out)) == N


def test_stale_lock_of_a_dead_run_is_taken_over(tmp_path, grey):
    out = tmp_path / "out"
    out.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    (out / LOCK_NAME).write_text(json.dumps({"pid": pid, "host": host_name(), "command": "shoreviz batch",
                                             "started_utc": "2026-01-01 00:00:00 UTC"}))
    p = _cli("batch", grey, "--charts", ENC, "--out", out, "--shore-height", "0")
    assert p.returncode == 0, p.stderr
    assert f"the run shoreviz batch (pid {pid} on {host_name()}" in p.stdout and "taking it over" in p.stdout
    assert len(_results(out)) == N


def test_positions_out_is_locked_and_atomic(tmp_path):
    from test_positions import LEVER, _flight, _model_csv, _photos

    rows = _flight(n_strip=4)
    folder, traj = _photos(tmp_path, rows)
    model = tmp_path / "eo.csv"
    _model_csv(model, rows)
    out = tmp_path / "out"
    args = ("positions", folder, "--at", model, "--at-crs", "EPSG:4979", "--lever-arm", ",".join(map(str, LEVER)),
            "--out", out, "-q")
    orphan = _dead_writer(out, "positions.csv")
    with run_lock(out, "shoreviz positions (the test)"):
        p = _cli(*args)
    assert p.returncode == 6 and "in use by shoreviz positions (the test)" in _one_line(p.stderr)
    old = os.umask(0o022)
    try:
        p = _cli(*args)
    finally:
        os.umask(old)
    assert p.returncode == 0, p.stderr
    assert not orphan.exists() and not _temporary(out)
    assert {f.name: stat.S_IMODE(f.stat().st_mode) for f in out.iterdir()} == \
        {n: 0o644 for n in ("positions.csv", "table2.csv", "table3.csv", "positions.json")}


def test_export_removes_orphans_locks_and_gets_the_umask_mode(tmp_path):
    from test_export import _batch

    d = _batch(tmp_path)
    out = tmp_path / "o"
    args = ("export", d, "--format", "csv", "--crs", "EPSG:32756", "--out", out, "-q")
    orphan = _dead_writer(out, "exterior.csv")  # a killed export's file: not "other files" in the folder
    with run_lock(out, "shoreviz export (the test)"):
        p = _cli(*args)
    assert p.returncode == 6 and "in use by shoreviz export (the test)" in _one_line(p.stderr)
    old = os.umask(0o022)
    try:
        p = _cli(*args)
    finally:
        os.umask(old)
    assert p.returncode == 0, p.stderr
    assert not orphan.exists()
    assert {f.name: stat.S_IMODE(f.stat().st_mode) for f in out.iterdir()} == \
        {n: 0o644 for n in ("exterior.csv", "exterior.prj", "export.json")}


def test_geotiff_on_a_full_disk_is_an_output_error(tmp_path, monkeypatch):
    import numpy as np

    from shoreviz.export.grid import grid_crs
    from shoreviz.export.ortho import OrthoGrid, write_geotiff

    og = OrthoGrid(grid_crs("EPSG:32756"), 500000.0, 6000000.0, 0.1, 64, 64)
    img = np.full((64, 64, 3), 100, np.uint8)
    ok = np.ones((64, 64), bool)
    old = os.umask(0o022)
    try:
        write_geotiff(tmp_path / "a.tif", img, ok, og)
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.tif").stat().st_mode) == 0o644

    def full(*a, **k):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(OutputError, match=f"^{re.escape(str(tmp_path))}: cannot write b.tif: no space left on device$"):
        write_geotiff(tmp_path / "b.tif", img, ok, og)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.tif"]


# --------------------------------------------------------------------------- slow: rendered photos
@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    """Ten 1368 x 912 photos over US5MD1MC with INS errors (~2 s each to render)."""
    from shoreviz.cameras.frame import FC6310R
    from shoreviz.synthetic import pick_views
    from shoreviz.synthetic.drone import scene_from_chart, simulate_photo

    chart = need(MD)
    s = 4
    cam = replace(FC6310R, width_px=FC6310R.width_px // s, height_px=FC6310R.height_px // s,
                  fx_px=FC6310R.fx_px / s, fy_px=FC6310R.fy_px / s, cx_px=FC6310R.cx_px / s, cy_px=FC6310R.cy_px / s)
    folder = tmp_path_factory.mktemp("small") / "photos"
    folder.mkdir()
    for i, pose in enumerate(pick_views(chart, N, seed=5, camera=cam)):
        d = 0.003
        scene = scene_from_chart(chart, (pose.lon_deg - 1.5 * d, pose.lat_deg - d, pose.lon_deg + 1.5 * d,
                                         pose.lat_deg + d), 0.0, seed=i)
        simulate_photo(folder / f"s{i:02d}.jpg", scene, pose, (0.8, -0.4, 0.3), camera=cam, seed=i)
    assert len(list(folder.glob("*.jpg"))) == N
    return folder


def _run_line(stdout: str) -> int:
    m = re.search(r"this run\s+(\d+)\s+photos", stdout)
    assert m, stdout
    return int(m.group(1))


@pytest.mark.slow  # ten rendered photos, corrected once (~40 s on a shared machine)
def test_two_concurrent_batches_share_no_work(tmp_path, flight):
    out = tmp_path / "out"
    args = [sys.executable, "-m", "shoreviz", "batch", str(flight), "--charts", str(ENC), "--out", str(out),
            "--shore-height", "0", "--wait"]
    procs = [subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=900) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [e for _, e in outs]
    ran = sorted(_run_line(o) for o, _ in outs)
    assert ran == [0, N], ran  # 10 corrections in all, not 20
    assert sum("waiting for it to end" in o for o, _ in outs) == 1
    results = _results(out)
    assert len(results) == N and all(r["status"] == "ok" for r in results.values())
    assert not _temporary(out)


@pytest.mark.slow  # ten rendered photos
def test_sigkill_mid_batch_then_resume_leaves_no_temporary_file(tmp_path, flight):
    out = tmp_path / "out"
    args = [sys.executable, "-m", "shoreviz", "batch", str(flight), "--charts", str(ENC), "--out", str(out),
            "--shore-height", "0", "--jobs", "2"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 600
    while len(list((out / "results").glob("*.json"))) < 3 and time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the batch and its workers, as the OOM killer or a power cut would
    proc.communicate(timeout=60)
    done = _results(out)
    assert 3 <= len(done) < N
    p = subprocess.run(args, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    assert "ended without releasing the folder; taking it over" in p.stdout
    assert not _temporary(out), _temporary(out)
    s = json.loads((out / "summary.json").read_text())
    assert s["n_results"] == N and s["timing"]["this_run"]["photos_skipped"] >= len(done)
    assert len(list((out / "recordings").glob("*.rrd"))) == N


@pytest.mark.slow  # ten rendered photos, on a real full disk
def test_real_full_disk_is_one_line_and_resumes(tmp_path, flight):
    """A 3 MB tmpfs (where one can be mounted): the recordings (~0.8 MB each) fill it mid-batch."""
    disk = tmp_path / "disk"
    _tmpfs(disk, "3m")
    try:
        out = disk / "out"
        args = ("batch", flight, "--charts", ENC, "--out", out, "--shore-height", "0", "--jobs", "2")
        p = _cli(*args)
        assert p.returncode == 5, p.stderr
        line = _one_line(p.stderr)
        assert "no space left on device" in line and str(out) in line and "run the same command again" in line
        assert not _temporary(out), _temporary(out)
        done = _results(out)
        assert 0 < len(done) < N and all(r["status"] == "ok" for r in done.values())
        moved = tmp_path / "moved"
        subprocess.run(["cp", "-a", str(out), str(moved)], check=True)
        subprocess.run(["umount", str(disk)], check=True)
        p = _cli(*args[:4], "--out", moved, *args[6:])  # the same folder, on a disk with room
        assert p.returncode == 0, p.stderr
        assert len(_results(moved)) == N and not _temporary(moved)
        assert {k: v["corrected"] for k, v in _results(moved).items() if k in done} == \
            {k: v["corrected"] for k, v in done.items()}
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)


# --------------------------------------------------------------------------- bad input (the sweep of every command)
def _refused(p, *words):
    """Exit code 2, one line, no traceback, naming ``words``."""
    assert p.returncode == 2, p.stderr
    line = _one_line(p.stderr)
    for w in words:
        assert w in line, (w, line)
    return line


def test_an_output_that_names_an_input_is_refused(tmp_path):
    """--json / --recording / --csv naming the photo, the chart or the reference CSV: before, the
    photo (or the chart, or the reference CSV) was replaced by the JSON, the recording or the
    statistics; now one line naming it, exit 2, and the input is unchanged."""
    from shoreviz.synthetic import demo_scene, write_geojson

    photo = _small_photo(tmp_path / "a.jpg", 54.534, 18.545)
    chart = tmp_path / "demo.geojson"
    write_geojson(chart, demo_scene()[1])
    ref = tmp_path / "ref.csv"
    ref.write_text("photo,yaw_deg,pitch_deg,roll_deg\na.jpg,1,2,3\n")
    (tmp_path / "res" / "results").mkdir(parents=True)
    result = tmp_path / "res" / "results" / "a.json"  # a result evaluate reads
    result.write_text(json.dumps({"photo": "a.jpg", "status": "ok", "initial": None, "corrected": None}))
    before = {f: f.read_bytes() for f in (photo, chart, ref, result)}
    shape = ("check-shape", photo, "--chart", chart, "--shore-height", "0")
    cases = [
        ((*shape, "--json", photo), "--json", "photo"),  # check-shape had no guard: the photo was replaced
        ((*shape, "--json", chart), "--json", "chart"),
        (("evaluate", tmp_path / "res", "--reference", ref, "--csv", result), "--csv",
         "result file results/a.json"),  # evaluate's result files were not inputs of the guard
        (("evaluate", tmp_path / "res", "--reference", ref, "--json", result), "--json",
         "result file results/a.json"),
        (("correct", photo, "--chart", chart, "--shore-height", "0", "--no-recording", "--json", photo), "--json",
         "photo"),
        (("correct", photo, "--chart", chart, "--shore-height", "0", "--recording", chart), "--recording", "chart"),
        (("reference", photo, "--center-point", "54.5341,18.545,0", "--yaw-ref", "10", "--json", photo), "--json",
         "photo"),
        (("evaluate", tmp_path / "res", "--reference", ref, "--csv", ref), "--csv", "reference CSV"),
    ]
    for args, option, what in cases:
        _refused(_cli(*args), option, f"names the {what} given as input")
    assert {f: f.read_bytes() for f in before} == before


@pytest.mark.parametrize("option,value", [("--alt", "nan"), ("--shore-height", "inf"), ("--yaw", "1e400"),
                                          ("--blur-sigma", "nan")])
def test_non_finite_option_values_are_refused(tmp_path, option, value):
    """nan / inf as a number: before, --alt nan ended as 'bbox must be ... got (nan, nan, nan, nan)', --blur-sigma
    nan ran; now typer's usage error naming the option, exit 2."""
    photo = _small_photo(tmp_path / "a.jpg", 38.97, -76.48)
    args = ["correct", photo, "--chart", tmp_path / "none.geojson", "--no-recording"]
    args += [option, value] if option == "--shore-height" else ["--shore-height", "0", option, value]
    p = _cli(*args)
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert f"Invalid value for '{option}'" in p.stderr and "is not a finite number" in p.stderr, p.stderr



@pytest.mark.parametrize("option,value", [("--roll", "1e9"), ("--pitch", "-200"), ("--yaw", "400")])
def test_angles_beyond_a_turn_are_refused(tmp_path, option, value):
    """An angle beyond a half turn (pitch, roll) or a full one (yaw) is a slip: before, --roll 1e9 ran a search
    from it and ended with a failure; now one line naming the option and the range, exit 2, before anything is
    read. The same option just within the range is taken (the chart is then the error)."""
    photo = _small_photo(tmp_path / "a.jpg", 38.97, -76.48)
    base = ["correct", photo, "--chart", tmp_path / "none.geojson", "--no-recording", "--shore-height", "0"]
    p = _cli(*base, option, value)
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    line = p.stderr.strip().splitlines()[-1]
    assert f"{option} " in line and "out of range" in line, p.stderr
    inside = {"--roll": "179", "--pitch": "-179", "--yaw": "359"}[option]
    q = _cli(*base, option, inside)
    assert q.returncode == 2 and "out of range" not in q.stderr and "none.geojson" in q.stderr, q.stderr


def test_two_outputs_naming_one_file_are_refused(tmp_path):
    """One path for two outputs of one command: before, the one written last replaced the other (correct's
    recording was lost under its JSON); now one line naming both options, exit 2, before anything runs."""
    photo = _small_photo(tmp_path / "a.jpg", 38.97, -76.48)
    ref = tmp_path / "ref.csv"
    ref.write_text("photo,yaw_deg,pitch_deg,roll_deg\na.jpg,1,2,3\n")
    (tmp_path / "res").mkdir()
    (tmp_path / "res" / "a.json").write_text(json.dumps({"photo": "a.jpg", "status": "ok"}))
    same = tmp_path / "same.out"
    cases = [
        (("correct", photo, "--chart", tmp_path / "none.geojson", "--shore-height", "0", "--json", same,
          "--recording", same), "--json and --recording"),
        (("evaluate", tmp_path / "res", "--reference", ref, "--csv", same, "--json", same), "--csv and --json"),
        (("reference", photo, "--center-point", "38.9701,-76.48,0", "--yaw-ref", "10", "--json", same, "--csv",
          same), "--json and --csv"),
        (("demo", "--out", tmp_path / "d", "--recording", tmp_path / "d" / "demo_photo.json"),
         "--recording and --out's demo_photo.json"),
    ]
    for args, options in cases:
        _refused(_cli(*args), str(same) if "demo" not in args else "demo_photo.json", f"{options} name the same file")
    assert not same.exists() and not (tmp_path / "d").exists()
    # '-' for both: the CSV and the JSON were interleaved on standard output, exit 0
    _refused(_cli("evaluate", tmp_path / "res", "--reference", ref, "--csv", "-", "--json", "-"),
             "--csv and --json both name '-' (standard output)")
    assert not (tmp_path / "res" / "evaluation.csv").exists()


@pytest.mark.parametrize("command", ["correct --json", "correct --recording", "check-shape --json", "simulate",
                                     "simulate-panorama", "reference --json", "evaluate --csv", "cache info --json"])
def test_a_folder_given_as_an_output_file_is_refused(tmp_path, command):
    """A folder where an output file goes: before, the command ran and then exited 5 ('cannot write ...: Is a
    directory'); it is bad input: one line naming the folder and the option, exit 2, before anything runs."""
    photo = _small_photo(tmp_path / "a.jpg", 38.97, -76.48)
    folder = tmp_path / "somedir"
    folder.mkdir()
    ref = tmp_path / "ref.csv"
    ref.write_text("photo,yaw_deg,pitch_deg,roll_deg\na.jpg,1,2,3\n")
    (tmp_path / "res").mkdir()
    (tmp_path / "res" / "a.json").write_text(json.dumps({"photo": "a.jpg", "status": "ok"}))
    chart = need(MD)
    args = {
        "correct --json": ("correct", photo, "--chart", chart, "--shore-height", "0", "--no-recording", "--json",
                           folder),
        "correct --recording": ("correct", photo, "--chart", chart, "--shore-height", "0", "--recording", folder),
        "check-shape --json": ("check-shape", photo, "--chart", chart, "--shore-height", "0", "--json", folder),
        "simulate": ("simulate", folder, "--no-clutter"),
        "simulate-panorama": ("simulate-panorama", folder, "--no-clutter"),
        "reference --json": ("reference", photo, "--center-point", "38.9701,-76.48,0", "--yaw-ref", "10", "--json",
                             folder),
        "evaluate --csv": ("evaluate", tmp_path / "res", "--reference", ref, "--csv", folder),
        "cache info --json": ("cache", "info", "--json", folder),
    }[command]
    option = command.split()[-1] if command.split()[-1].startswith("--") else "OUT"
    _refused(_cli(*args), f"{folder}: {option} names a folder")
    assert not list(folder.iterdir())


def test_simulate_and_demo_bad_values(tmp_path):
    """simulate at a position off the chart: before an AttributeError traceback ('NoneType' ... 'intersection');
    a negative --seed: before numpy's ValueError traceback (simulate, demo, simulate-panorama); demo --out naming
    a file: before FileExistsError. Now one line, exit 2; also for an --out under a file."""
    chart = need(MD)
    _refused(_cli("simulate", tmp_path / "s2.jpg", "--chart", chart, "--lat", "47.27", "--lon", "-122.42"),
             f"{chart}: no charted land or structure", "outside the chart, which covers lat 38.9250..39.0000")
    for args in (("simulate", tmp_path / "s4.jpg", "--seed", "-1"), ("demo", "--seed", "-1", "--no-recording"),
                 ("simulate-panorama", tmp_path / "p.jpg", "--seed", "-1")):
        _refused(_cli(*args), "--seed must be a non-negative integer, not -1")
    photo = _small_photo(tmp_path / "p1.jpg", 38.97, -76.48)
    kept = photo.read_bytes()
    for ship in ((), ("--ship",)):
        _refused(_cli("demo", *ship, "--out", photo, "--no-recording"), f"{photo}: --out names a file, not a folder")
        # a folder under a file: a slip in the path, said before anything runs (as for every output under a file)
        _refused(_cli("demo", *ship, "--out", photo / "sub", "--no-recording"), f"lies under {photo}, which is a file")
    assert photo.read_bytes() == kept
    assert not list(tmp_path.glob("s[24]*")) and not list(tmp_path.glob("p.*"))


@pytest.mark.parametrize("option,value,words", [
    ("--sigma-max", "1e6", "--sigma-max must be above 0 and at most 180 (deg), not 1e+06"),
    ("--sigma-max", "181", "--sigma-max must be above 0 and at most 180 (deg), not 181"),
    ("--keep-best", "100000", "--keep-best must be within 1..200, not 100000"),
    ("--keep-best", "0", "--keep-best must be within 1..200, not 0"),
    ("--radius-factor", "-1", "--radius-factor must be positive, not -1"),
])
def test_search_options_are_bounded_and_named(tmp_path, option, value, words):
    """--sigma-max 1e6 asked for 79 GiB (a traceback), --keep-best 100000 was killed by the OOM killer; a range
    error named the dataclass field (sigma_max_deg). Now the bound is refused before anything is read, one line
    naming the option and its value, exit 2 (the chart does not exist: it would be the error otherwise)."""
    photo = _small_photo(tmp_path / "a.jpg", 38.97, -76.48)
    _refused(_cli("correct", photo, "--chart", tmp_path / "none.geojson", "--shore-height", "0", "--no-recording",
                  option, value), words)


def test_search_bounds_are_the_documented_ones():
    from shoreviz.matcher.params import SearchParams

    SearchParams(sigma_max_deg=180.0, keep_best=200)  # the bounds themselves are taken
    for kw in ({"sigma_max_deg": 180.01}, {"keep_best": 201}):
        with pytest.raises(ValueError, match="at most 180|within 1..200"):
            SearchParams(**kw)


def test_reference_yaw_and_photopoint_ranges(tmp_path):
    """reference --yaw-ref 720 exited 0 with yaw 0; a --center-point 9000 km away (0,0,0) gave a roll of -50 deg.
    Now: the yaw within -360..360 as correct's --yaw, a photopoint within 50 km of the camera, or one line naming
    the option, exit 2. Just inside both is taken."""
    photo = _small_photo(tmp_path / "a.jpg", 38.97, -76.48)
    near = "38.9705,-76.48,0"
    _refused(_cli("reference", photo, "--center-point", near, "--yaw-ref", "720"),
             "--yaw-ref 720: out of range (the yaw is in -360..360 deg)")
    _refused(_cli("reference", photo, "--center-point", near, "--yaw-ref", "-360.5"), "--yaw-ref -360.5: out of range")
    _refused(_cli("reference", photo, "--center-point", "0,0,0", "--yaw-ref", "10"),
             "--center-point 0,0,0: 8151.5 km from the camera", "(50 km)")
    _refused(_cli("reference", photo, "--center-point", near, "--axis-point", "38.5,-76.48,0"),
             "--axis-point 38.5,-76.48,0: 52.2 km from the camera")
    ok = _cli("reference", photo, "--center-point", "38.8,-76.48,0", "--yaw-ref", "359")  # 18.9 km, yaw 359
    assert ok.returncode == 0, ok.stderr


def test_unknown_statuses_are_refused_and_the_summary_counts_the_given_ones(tmp_path):
    """--statuses bogus ran (evaluate: statistics of no photo; export: an empty export), exit 0; now one line naming
    the bad value and the statuses, exit 2. evaluate's "corrected within" line counted every status whatever
    --statuses said (the table honoured it); now it counts the photos of those statuses and says which."""
    res = tmp_path / "res"
    res.mkdir()
    angles = lambda y: {"yaw_deg": y, "pitch_deg": 0.0, "roll_deg": 0.0}  # noqa: E731
    for name, status, corrected in (("a", "ok", angles(10.0)), ("d", "degenerate", angles(12.0)),
                                    ("e", "failed", None)):
        (res / f"{name}.json").write_text(json.dumps({"photo": f"{name}.jpg", "status": status,
                                                      "initial": angles(11.0), "corrected": corrected}))
    ref = tmp_path / "ref.csv"
    ref.write_text("photo,yaw_deg,pitch_deg,roll_deg\na.jpg,10,0,0\nd.jpg,10,0,0\ne.jpg,10,0,0\n")
    valid = "the statuses are ok, degenerate, ambiguous, no_shoreline, horizon_only, failed"
    _refused(_cli("evaluate", res, "--reference", ref, "--statuses", "ok,bogus"), "--statuses: unknown status 'bogus'",
             valid)
    _refused(_cli("export", res, "--format", "csv", "--out", tmp_path / "o", "--statuses", "bogus"),
             "--statuses: unknown status 'bogus'", valid)
    assert not (res / "evaluation.csv").exists() and not (tmp_path / "o").exists()
    for statuses, line in (("ok", "corrected within 0.1 deg: 1 of 1 with status ok"),
                           ("ok,degenerate", "corrected within 0.1 deg: 1 of 2 with status ok, degenerate"),
                           ("degenerate,failed", "corrected within 0.1 deg: 0 of 2 with status degenerate, failed")):
        p = _cli("evaluate", res, "--reference", ref, "--statuses", statuses, "--csv", "-")
        assert p.returncode == 0, p.stderr
        assert line in " ".join(p.stderr.split()), p.stderr


def _wa_copy(tmp_path) -> Path:
    folder = tmp_path / "wa"
    folder.mkdir()
    for f in need(WA).parent.iterdir():
        (folder / f.name).write_bytes(f.read_bytes())  # (not copy: the shared files are read-only)
    return folder / WA.name


def test_s57_update_files_that_cannot_be_applied(tmp_path):
    """A garbled, empty or missing update file: before, GDAL dropped it and every later update without a word
    (the cell read as its base); a truncated one: 'not a vector chart' naming the base. Now one line naming
    the update file, exit 2."""
    from shoreviz.errors import ChartError
    from shoreviz.sources.chart import read_shoreline

    base = _wa_copy(tmp_path)
    stem = base.parent / base.stem
    good = {n: Path(f"{stem}.{n:03d}").read_bytes() for n in range(1, 5)}

    def reset():
        for n, data in good.items():
            Path(f"{stem}.{n:03d}").write_bytes(data)

    Path(f"{stem}.002").write_bytes(b"garbage" * 10)
    with pytest.raises(ChartError, match=r"US5WA22M\.002: not an S-57 update file"):
        read_shoreline(base)
    reset()
    Path(f"{stem}.001").write_bytes(b"")
    with pytest.raises(ChartError, match=r"US5WA22M\.001: not an S-57 update file"):
        read_shoreline(base)
    reset()
    Path(f"{stem}.002").unlink()
    with pytest.raises(ChartError, match=r"update file US5WA22M\.002 is missing .*up to US5WA22M\.004"):
        read_shoreline(base)
    reset()
    Path(f"{stem}.001").unlink()  # as a re-issued cell's folder: its updates start later
    with pytest.raises(ChartError, match=r"its updates start at US5WA22M\.002, not US5WA22M\.001"):
        read_shoreline(base)
    reset()
    Path(f"{stem}.003").write_bytes(good[3][: len(good[3]) // 2])
    p = _cli("check-shape", "--chart", base, "--shore-height", "0", "--lat", "47.27", "--lon", "-122.42", "--alt",
             "100", "--yaw", "0", "--pitch", "0", "--roll", "0")
    _refused(p, str(base), "its update files (US5WA22M.001 .. US5WA22M.004) cannot be applied")
    reset()
    assert read_shoreline(base).lines  # the control: the intact copy reads


def test_reference_and_trajectory_files_that_are_not_text_or_not_finite(tmp_path):
    """A reference CSV that is not UTF-8: before a UnicodeDecodeError traceback (evaluate, reference --csv);
    a NaN angle: before counted as a reference. The AT CSV and the trajectory: the same decode error."""
    from shoreviz.errors import InputError
    from shoreviz.positions.compare import read_trajectory
    from shoreviz.positions.exterior import read_exterior_csv
    from shoreviz.sources.references import read_references

    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"photo,yaw_deg,pitch_deg,roll_deg\n\xff\xfe,1,2,3\n")
    nan = tmp_path / "nan.csv"
    nan.write_text("photo,yaw_deg,pitch_deg,roll_deg\na.jpg,nan,2,3\n")
    with pytest.raises(InputError, match="bin.csv: not a reference CSV .not UTF-8 text"):
        read_references(binary)
    with pytest.raises(InputError, match="nan.csv, line 2: angles must be finite numbers"):
        read_references(nan)
    with pytest.raises(InputError, match="bin.csv: not an AT CSV .not UTF-8 text"):
        read_exterior_csv(binary, "EPSG:4979")
    with pytest.raises(InputError, match="bin.csv: not a trajectory .not UTF-8 text"):
        read_trajectory(binary, ["a.jpg"])
    (tmp_path / "res").mkdir()
    (tmp_path / "res" / "a.json").write_text(json.dumps({"photo": "a.jpg", "status": "ok"}))
    _refused(_cli("evaluate", tmp_path / "res", "--reference", binary, "--csv", "-"), "bin.csv", "not UTF-8")
    _refused(_cli("evaluate", tmp_path / "res", "--reference", tmp_path / "ref.csv", "--tolerance", "-1"),
             "--tolerance must be at least 0")


def test_view_simulate_and_positions_bad_values(tmp_path):
    """view of a photo: before rerun's own failure, exit 1; a port out of range: the same. simulate --height -10:
    before a ValueError traceback. positions of an empty folder: now names it."""
    photo = _small_photo(tmp_path / "a.jpg", 38.97, -76.48)
    _refused(_cli("view", photo), "a.jpg: not a Rerun recording")
    _refused(_cli("view", photo, "--web-port", "99999999"), "--web-port must be a TCP port")
    _refused(_cli("simulate", tmp_path / "s.jpg", "--height", "-10", "--no-clutter"), "--height must be above 0")
    assert not (tmp_path / "s.jpg").exists()
    (tmp_path / "empty").mkdir()
    (tmp_path / "at.csv").write_text("photo,x,y,z\na.jpg,-76.48,38.97,100\n")
    _refused(_cli("positions", tmp_path / "empty", "--at", tmp_path / "at.csv", "--at-crs", "EPSG:4979"),
             "empty: no photos")
