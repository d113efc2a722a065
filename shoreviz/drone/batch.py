"""A whole flight: every photo corrected against the best chart cell, with resume.

Layout of the output folder ``DIR``:

* ``results/<photo stem>.json``: the photo's result, the JSON of ``correct``; for a photo
  that could not be corrected at all, ``{"photo", "chart", "status": "error" | "no_chart",
  "warnings": [{"code", "message"}], "timings_s": {"total"}, "version"}``;
* ``recordings/<photo stem>.rrd``: its Rerun recording (unless recording is off);
* ``summary.csv`` and ``summary.json``, rebuilt from the results at the end of every run
  (also an interrupted one): of every result in ``results/``, this run's photos first (in their
  order), then those of earlier runs' other photos (by file name);
* ``batch.json``: the correction options, so that a re-run with other options cannot mix
  its results with these;
* ``.shoreviz.lock``: held while a run works in ``DIR`` (shoreviz.io.run_lock): a second run
  on the same folder waits (``wait``) or stops with a message naming the first, so that no
  photo is corrected twice. A run first removes the temporary files that interrupted runs
  left in ``DIR``, ``results/`` and ``recordings/`` (shoreviz.io.remove_orphans).

Every file is written under a temporary name and renamed, the recording before the
result: a result file is the proof that a photo is done. A re-run skips the photos whose
result holds a correction status (``ok``, ``degenerate``, ``ambiguous``, ``no_shoreline``, ``failed``) and,
when recording, whose recording exists; ``error`` and ``no_chart`` photos are tried again
(they cost no search, and the input may have been fixed).

An output that cannot be written (a full disk, a quota, a read-only folder) stops the run:
the photos not started are cancelled, the running workers are stopped, their temporary
files removed, and the :class:`~shoreviz.errors.OutputError` is raised once the summary of
the results so far is written (if it can be). The next run resumes.

Photos run in this process (one job), in a pool of spawned processes, or as tasks of a
running dask.distributed scheduler (photos, charts and ``DIR`` must then be at the same
paths on every worker). This module never imports a UI library: the caller gets each
photo's summary row through a callback.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
import signal
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

from .. import __version__
from ..errors import InputError, OutputError, ShorevizError
from ..io import LockOwner, atomic_write_bytes, remove_orphans, run_lock
from ..status import Status
from .catalog import Cell, open_catalog, photo_footprint, select_cell
from .params import BatchOptions, CorrectParams, Overrides

PHOTO_SUFFIXES = (".jpg", ".jpeg")
CORRECTED = (Status.OK, Status.DEGENERATE, Status.HORIZON_ONLY)  # a correction was computed (exit code 0 of correct)
DONE = CORRECTED + (Status.AMBIGUOUS, Status.NO_SHORELINE, Status.FAILED)  # the statuses of correct: nothing to redo
ANGLES = ("yaw_deg", "pitch_deg", "roll_deg")
COLUMNS = (("file", "status", "chart")
           + tuple(f"{kind}_{a}" for kind in ("initial", "corrected", "correction", "std") for a in ANGLES)
           + ("warnings", "error", "seconds"))


@dataclass(frozen=True)
class PhotoTask:
    """One photo's work, sent to a worker (everything in it pickles)."""

    photo: str
    result_path: str
    recording_path: str | None
    cells: tuple[Cell, ...]
    params: CorrectParams
    overrides: Overrides
    record_all_candidates: bool = False


@dataclass(frozen=True)
class BatchReport:
    """The outcome of a batch: the summary rows, summary.json's content, and whether it was interrupted."""

    rows: tuple[dict, ...]  # one summary row per photo with a result, in photo order
    summary: dict  # the content of summary.json
    interrupted: bool


# --------------------------------------------------------------------------- inputs
def list_photos(paths: Iterable[str | os.PathLike]) -> tuple[Path, ...]:
    """Photo files given as files (taken as they are) or folders (their JPEGs, by name)."""
    photos: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(f for f in p.iterdir() if f.is_file() and f.suffix.lower() in PHOTO_SUFFIXES)
            if not found:
                raise InputError(f"{p}: no photos (*.jpg, *.jpeg) in the folder")
            photos.extend(found)
        elif p.is_file():
            photos.append(p)
        else:
            raise InputError(f"{p}: no such photo or folder")
    by_stem: dict[str, Path] = {}
    for p in photos:
        other = by_stem.setdefault(p.stem, p)
        if other != p:
            raise InputError(f"{p}: has the same name as {other}; their results would overwrite each other "
                             "(run them as two batches with different --out)")
    return tuple(by_stem.values())


def _options_record(opts: BatchOptions) -> dict:
    """The options that decide a photo's result (not how or where it runs)."""
    params = dataclasses.replace(opts.params, keep_image=False)
    return json.loads(json.dumps({"charts": str(Path(opts.charts).resolve()),
                                  "params": dataclasses.asdict(params),
                                  "overrides": dataclasses.asdict(opts.overrides)}))


def _claim_out_dir(opts: BatchOptions) -> None:
    """Create DIR and batch.json, or check that DIR's results were made with these options."""
    out = Path(opts.out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: --out must be a folder, and this is a file")
    record = _options_record(opts)
    marker = out / "batch.json"
    if marker.is_file():
        try:
            old = json.loads(marker.read_text())["options"]
        except (OSError, ValueError, KeyError, TypeError):
            raise InputError(f"{marker}: unreadable; remove it, or choose another --out") from None
        before, now = _flat(old), _flat(record)
        changed = [f"{k} {before.get(k)!r} -> {now.get(k)!r}" for k in sorted(before.keys() | now.keys())
                   if before.get(k) != now.get(k)]
        if changed:
            raise InputError(f"{marker}: the results in {out} were made with other options ({'; '.join(changed)}); "
                             "choose another --out (or remove the folder to start again)")
        return
    atomic_write_bytes(marker, _json_bytes({"options": record, "version": __version__}))


def _flat(d: dict, prefix: str = "") -> dict:
    out: dict = {}
    for k, v in d.items():
        out.update(_flat(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out


def _json_bytes(data) -> bytes:
    return (json.dumps(data, indent=2, allow_nan=False) + "\n").encode()


def _load_result(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and "status" in data else None


def _is_done(task: PhotoTask) -> dict | None:
    """The photo's result if it holds a correction status (and its recording exists)."""
    data = _load_result(Path(task.result_path))
    if data is None or data["status"] not in DONE:
        return None
    if task.recording_path is not None and not Path(task.recording_path).is_file():
        return None
    return data


# --------------------------------------------------------------------------- one photo
def process_photo(task: PhotoTask) -> dict:
    """Select the chart cell, correct the photo, write its recording and result; its summary row.

    A photo's bad input or a failure in the code gives a result with status ``error``;
    nothing is raised but KeyboardInterrupt, which leaves no temporary file behind.
    """
    t0 = time.perf_counter()
    chart = None
    try:
        selection = select_cell(task.cells, photo_footprint(task.photo, task.params, task.overrides))
        if selection is None:
            data = _no_result(task, "no_chart", None, f"{task.photo}: no chart cell covers the photo's footprint "
                              f"(cells: {', '.join(c.describe() for c in task.cells)})", t0)
        else:
            chart = selection.cell.path
            data = _correct(task, chart).as_dict()
            more = selection.warning()
            if more is not None:
                data["warnings"].append({"code": more[0], "message": more[1]})
    except OutputError:
        raise  # not the photo's fault: the run stops
    except ShorevizError as e:
        data = _no_result(task, "error", chart, str(e), t0)
    except Exception as e:  # a bug must not stop the batch: the photo reports it
        data = _no_result(task, "error", chart, f"{task.photo}: {type(e).__name__}: {e}", t0)
    atomic_write_bytes(task.result_path, _json_bytes(data))
    return summary_row(data)


def _correct(task: PhotoTask, chart: str):
    from .pipeline import correct  # not imported by a resume that has nothing to do

    if task.recording_path is None:
        return correct(task.photo, chart, task.params, task.overrides)
    from ..recording import Recorder

    with Recorder(task.recording_path, record_all_candidates=task.record_all_candidates) as recorder:
        return correct(task.photo, chart, task.params, task.overrides, observers=[recorder])


def _no_result(task: PhotoTask, status: str, chart: str | None, message: str, t0: float) -> dict:
    return {"photo": task.photo, "chart": chart, "status": status,
            "warnings": [{"code": status, "message": message}],
            "timings_s": {"total": round(time.perf_counter() - t0, 4)}, "version": __version__}


def summary_row(data: dict) -> dict:
    """One summary.csv row from a photo's result JSON."""
    row = {"file": data.get("photo"), "status": data["status"], "chart": data.get("chart")}
    for kind, key in (("initial", "initial"), ("corrected", "corrected"), ("correction", "correction"),
                      ("std", "std_deg")):
        angles = data.get(key) or {}
        for a in ANGLES:
            row[f"{kind}_{a}"] = angles.get(a)
    row["warnings"] = ";".join(w["code"] for w in data.get("warnings", []))
    row["error"] = data["warnings"][0]["message"] if data["status"] in ("error", "no_chart") else ""
    row["seconds"] = (data.get("timings_s") or {}).get("total")
    return row


# --------------------------------------------------------------------------- executors
def _init_worker(cv_threads: int) -> None:
    """A pool worker: OpenCV shares the cores with the other workers; Ctrl-C is the parent's."""
    import cv2

    cv2.setNumThreads(cv_threads)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_pool(tasks: Sequence[PhotoTask], jobs: int, on_row: Callable[[dict], None]) -> None:
    """At most ``jobs`` photos are handed to the pool at a time, so that on Ctrl-C only the
    running ones are left to finish their files."""
    import multiprocessing

    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_init_worker, initargs=(max(1, (os.cpu_count() or 1) // jobs),))
    queue: list[PhotoTask] = list(reversed(tasks))
    running: dict = {}
    try:
        while queue or running:
            while queue and len(running) < jobs:
                task = queue.pop()
                running[pool.submit(process_photo, task)] = task
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in done:
                task = running.pop(future)
                try:
                    row = future.result()
                except BrokenProcessPool:
                    raise ShorevizError(f"a worker process died (out of memory?) while correcting {task.photo} or "
                                        "another photo; run the same command again to resume") from None
                except OutputError:
                    _stop_workers(pool)  # the others would fail the same way: do not wait for them
                    raise
                on_row(row)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        for future in running:  # those that finished after Ctrl-C
            if future.done() and not future.cancelled() and future.exception() is None:
                on_row(future.result())


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate the pool's worker processes and wait for them to be gone (their temporary files
    are then orphans that :func:`shoreviz.io.remove_orphans` removes)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # no public API before Python 3.14
    for p in procs:
        p.terminate()
    for p in procs:
        p.join(10)


def _run_dask(tasks: Sequence[PhotoTask], scheduler: str, on_row: Callable[[dict], None]) -> None:
    try:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed
    except ImportError:
        raise InputError("--executor dask needs the optional extra: pip install 'shoreviz[dask]'") from None
    try:
        client = Client(scheduler, timeout="20s")
    except (OSError, TimeoutError, ValueError) as e:
        raise InputError(f"--scheduler {scheduler}: cannot connect to a dask scheduler ({e})") from None
    with client:
        futures = client.map(process_photo, tasks, pure=False)
        try:
            for future in dask_completed(futures):
                on_row(future.result())
        finally:
            client.cancel(futures)


# --------------------------------------------------------------------------- the batch
def run_batch(photos: Sequence[str | os.PathLike], opts: BatchOptions,
              on_start: Callable[[int, int, tuple[Cell, ...]], None] = lambda n, done, cells: None,
              on_row: Callable[[dict, bool], None] = lambda row, skipped: None,
              on_wait: Callable[[LockOwner | None], None] = lambda owner: None,
              on_lock: Callable[[LockOwner | None, list[Path]], None] = lambda stale, removed: None) -> BatchReport:
    """Correct every photo not done yet; write the summary. ``on_start(n_photos, n_done, cells)``
    is called once, ``on_row(row, skipped)`` once per photo (skipped: done by an earlier run).
    ``on_wait(owner)``: another run holds DIR and ``opts.wait`` is set; ``on_lock(stale, removed)``:
    DIR is ours, after the lock of a run that died (``stale``) and orphaned temporary files
    (``removed``)."""
    paths = list_photos(photos)
    cells = open_catalog(opts.charts)
    out = Path(opts.out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: --out must be a folder, and this is a file")
    with run_lock(out, "shoreviz batch", wait=opts.wait, on_wait=on_wait) as lock:
        removed = remove_orphans(out, out / "results", out / "recordings")
        on_lock(lock.stale, removed)
        return _run_locked(paths, cells, opts, on_start, on_row)


def _run_locked(paths, cells, opts: BatchOptions, on_start, on_row) -> BatchReport:
    _claim_out_dir(opts)
    out = Path(opts.out_dir)
    tasks, done = [], []
    for p in paths:
        task = PhotoTask(str(p), str(out / "results" / f"{p.stem}.json"),
                         str(out / "recordings" / f"{p.stem}.rrd") if opts.record else None,
                         cells, opts.params, opts.overrides, opts.record_all_candidates)
        data = _is_done(task)
        if data is None:
            tasks.append(task)
        else:
            done.append(data)
    on_start(len(paths), len(done), cells)
    for data in done:
        on_row(summary_row(data), True)
    t0 = time.perf_counter()
    interrupted = False
    failure: OutputError | None = None
    n_ran = 0

    def ran(row):
        nonlocal n_ran
        n_ran += 1
        on_row(row, False)

    try:
        if opts.executor == "dask":
            _run_dask(tasks, str(opts.scheduler), ran)
        elif opts.jobs == 1:
            for task in tasks:
                ran(process_photo(task))
        else:
            _run_pool(tasks, opts.jobs, ran)
    except KeyboardInterrupt:
        interrupted = True
    except OutputError as e:
        interrupted, failure = True, e
    # those of the stopped workers, and of an earlier run's that were still dying when this one began
    remove_orphans(out, out / "results", out / "recordings")
    wall_s = time.perf_counter() - t0
    results = [_load_result(out / "results" / f"{p.stem}.json") for p in paths]
    earlier = _earlier_results(out, {p.stem for p in paths})
    rows = tuple(summary_row(d) for d in results + earlier if d is not None)
    summary = _summary(rows, len(paths) + len(earlier), len(done), n_ran, wall_s, opts, cells, interrupted)
    summary["n_photos_this_run"], summary["n_earlier_results"] = len(paths), len(earlier)
    try:
        _write_summary(out, rows, summary)
    except OutputError:
        if failure is None:
            raise
    if failure is not None:
        raise OutputError(f"{failure}; stopped with {len(rows)} of {len(paths)} photos done (their results are "
                          "kept): make room and run the same command again to resume") from failure
    return BatchReport(rows, summary, interrupted)


def _earlier_results(out: Path, stems: set[str]) -> list[dict | None]:
    """The results in DIR of photos not among this run's (an earlier run's, with the same options: batch.json),
    by file name: the summary describes every result in the folder, not only this run's photos."""
    files = sorted(f for f in (out / "results").glob("*.json") if f.is_file() and f.stem not in stems)
    return [d for d in (_load_result(f) for f in files) if d is not None]


def _summary(rows, n_photos, n_skipped, n_ran, wall_s, opts, cells, interrupted) -> dict:
    counts = Counter(r["status"] for r in rows)
    seconds = [r["seconds"] for r in rows if r["seconds"] is not None]
    n_corrected = sum(counts[s] for s in CORRECTED)
    return {
        "n_photos": n_photos,
        "n_results": len(rows),
        "n_pending": n_photos - len(rows),
        "interrupted": interrupted,
        "counts": dict(sorted(counts.items())),
        "success_rate": n_corrected / len(rows) if rows else None,
        "timing": {
            "this_run": {"photos_run": n_ran, "photos_skipped": n_skipped, "wall_s": round(wall_s, 3),
                         "wall_s_per_photo": round(wall_s / n_ran, 3) if n_ran else None,
                         "jobs": opts.jobs, "executor": opts.executor},
            "photo_s_total": round(sum(seconds), 3),
            "photo_s_mean": round(sum(seconds) / len(seconds), 3) if seconds else None,
        },
        "charts": opts.charts,
        "cells": [c.describe() for c in cells],
        "version": __version__,
    }


def _write_summary(out: Path, rows, summary: dict) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    atomic_write_bytes(out / "summary.csv", buf.getvalue().encode())
    atomic_write_bytes(out / "summary.json", _json_bytes(summary))
