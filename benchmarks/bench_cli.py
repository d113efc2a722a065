"""Benchmark of the command line as a user runs it: start-up, one photo against its floor, a batch resume.

    python benchmarks/bench_cli.py [--repeats 5] [--photos 3] [--batch 8] [--batch-repeats 2]

Every figure is the median of runs that alternate with the runs they are compared to (the
machine is shared and noisy: alternating spreads its load over both sides):

* ``shoreviz --help`` against ``python -c "import typer, rich.console"`` (the cost of the
  interface library alone);
* ``shoreviz correct PHOTO --no-recording -q`` per photo against the floor: one process that
  reads the same photo, blurs it, runs Canny and the distance transform (what any edge
  matcher must pay); with the parsed-chart cache warm (one discarded run per photo), as
  for every photo of a flight after the first. The same with the recording (the default)
  is printed beside it. Then where the time of one ``correct`` goes: the stage times the
  command reports (``--json``; trust in its parts: the valley walk, the runner-up seeds with
  their 1-D scans, the runner-up descents, and issue 20's yardstick, valley walk + seeds
  over the search), and the rest of the process (start-up and imports);
* ``shoreviz batch`` of --batch photos (-j 1, no recording) from an empty output folder,
  against the same command run again on the finished folder (resume: nothing to do).

Photos: simulated 5472 x 3648 photos over the two shared charts (as bench_correct.py).
The chart cache is a temporary folder of this run (SHOREVIZ_CACHE_DIR), never the user's.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENC = ROOT.parent / "shared" / "data" / "enc"
SHOREVIZ = str(Path(sys.executable).with_name("shoreviz"))

FLOOR = ("import sys, cv2\n"
         "img = cv2.imread(sys.argv[1], cv2.IMREAD_GRAYSCALE)\n"
         "edges = cv2.Canny(cv2.GaussianBlur(img, (0, 0), 1.0), 150, 225)\n"
         "d = cv2.distanceTransform(cv2.compare(edges, 0, cv2.CMP_EQ), cv2.DIST_L2, cv2.DIST_MASK_5)\n")

# the stages `correct` reports in timings_s, in the order they run
STAGES = ("metadata", "chart", "decode", "undistort", "edges", "distance_field", "search", "refine",
          "observability", "trust")


# the parts of the trust stage it reports in trust.timings_s
TRUST_PARTS = ("valley", "runner_up_seeds", "runner_up_descents")

CPU: dict[str, list[float]] = {}  # per command line: the CPU seconds (user + system) of each timed run


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def wall(cmd: list[str], env: dict, check: bool = True) -> float:
    """Wall seconds of one run of ``cmd``; its CPU seconds (all its threads) are kept in CPU."""
    c0, t0 = _children_cpu(), time.perf_counter()
    p = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, check=False)
    t = time.perf_counter() - t0
    CPU.setdefault(" ".join(cmd), []).append(_children_cpu() - c0)
    if check and p.returncode not in (0, 1):
        sys.exit(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr}")
    return t


def alternate(a: list[str], b: list[str], n: int, env: dict) -> tuple[list[float], list[float]]:
    """n runs of a and of b: a, b, b, a, a, b, ... (after one discarded run of each)."""
    wall(a, env)
    wall(b, env)
    ta, tb = [], []
    for i in range(n):
        first, second = (a, b) if i % 2 == 0 else (b, a)
        t1, t2 = wall(first, env), wall(second, env)
        (ta, tb)[first is b].append(t1)
        (ta, tb)[second is b].append(t2)
    return ta, tb


def make_photos(folder: Path, n: int, seed: int):
    """bench_correct's simulated photos: (photo, chart) pairs over the shared cells."""
    from bench_correct import photos  # the benchmarks' one photo generator

    return list(photos(folder, n, seed))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5, help="runs each way per comparison")
    ap.add_argument("--photos", type=int, default=3, help="photos for the correct/floor comparison")
    ap.add_argument("--batch", type=int, default=8, help="photos in the batch (0: skip the batch)")
    ap.add_argument("--batch-repeats", type=int, default=2, help="first runs and resumes of the batch")
    ap.add_argument("--seed", type=int, default=900)
    args = ap.parse_args()

    tmp = Path(tempfile.mkdtemp(prefix="shoreviz-bench-cli-"))
    env = dict(os.environ, SHOREVIZ_CACHE_DIR=str(tmp / "cache"))
    env.pop("SHOREVIZ_NO_CACHE", None)
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # as installed: the bytecode of shoreviz is cached, as it is of typer
    try:
        # --- start-up
        base_cmd, help_cmd = [sys.executable, "-c", "import typer, rich.console"], [SHOREVIZ, "--help"]
        base, helped = alternate(base_cmd, help_cmd, args.repeats, env)
        mb, mh = statistics.median(base), statistics.median(helped)
        cb, ch = (statistics.median(CPU[" ".join(c)][1:]) for c in (base_cmd, help_cmd))  # without the warm-up
        print(f"shoreviz --help: {mh:.3f} s; python -c 'import typer, rich.console': {mb:.3f} s; "
              f"ratio {mh / mb:.2f} (median of {args.repeats} alternating runs each); CPU time "
              f"{ch:.3f} s against {cb:.3f} s, ratio {ch / cb:.2f}")

        # --- one photo against the floor
        n_photos = max(args.photos, args.batch)
        if not n_photos:
            return
        print(f"rendering {n_photos} photos (5472 x 3648) ...", flush=True)
        photos = make_photos(tmp / "photos", n_photos, args.seed)
        if args.photos:
            correct_against_floor(photos[:args.photos], args.repeats, env, tmp)
        if args.batch:
            batch_resume(photos[:args.batch], args.batch_repeats, env, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def correct_against_floor(photos, repeats: int, env: dict, tmp: Path) -> None:
    """`shoreviz correct` per photo against the read+Canny+distance floor, and its stage times."""
    ratios, rec_ratios, fl, co, cr = [], [], [], [], []
    stage_rows = []
    for sp, cell in photos:
        base_cmd = [SHOREVIZ, "correct", str(sp.path), "--chart", str(cell), "--shore-height",
                    str(sp.shore_height_m), "-q"]
        floor_cmd = [sys.executable, "-c", FLOOR, str(sp.path)]
        f, c = alternate(floor_cmd, base_cmd + ["--no-recording"], repeats, env)
        f2, r = alternate(floor_cmd, base_cmd + ["--recording", str(tmp / "r.rrd")], max(2, repeats // 2),
                          env)
        fl.append(statistics.median(f))
        co.append(statistics.median(c))
        cr.append(statistics.median(r))
        ratios.append(statistics.median(c) / statistics.median(f))
        rec_ratios.append(statistics.median(r) / statistics.median(f2))
        js = tmp / "one.json"
        t0 = time.perf_counter()
        subprocess.run(base_cmd + ["--no-recording", "--json", str(js)], env=env, check=False,
                       stdout=subprocess.DEVNULL)
        w = time.perf_counter() - t0
        data = json.loads(js.read_text())
        timings = data["timings_s"]
        for k, v in ((data.get("trust") or {}).get("timings_s") or {}).items():
            timings[f"trust.{k}"] = v
        subprocess.run([SHOREVIZ, "--no-cache", *base_cmd[1:], "--no-recording", "--json", str(js)], env=env,
                       check=False, stdout=subprocess.DEVNULL)
        timings["chart_no_cache"] = json.loads(js.read_text())["timings_s"].get("chart", float("nan"))
        stage_rows.append((w, timings))
    print(f"shoreviz correct --no-recording: {statistics.median(co):.2f} s per photo; floor (read + Canny + "
          f"distance transform, one process): {statistics.median(fl):.2f} s; ratio {statistics.median(ratios):.2f} "
          f"(median over {len(photos)} photos of per-photo medians of {repeats} alternating runs; chart "
          "cache warm)")
    print(f"shoreviz correct with its recording: {statistics.median(cr):.2f} s per photo; ratio to the floor "
          f"{statistics.median(rec_ratios):.2f}")
    print("where the time of one `shoreviz correct --no-recording` goes (median over the photos, s):")
    walls = [w for w, _ in stage_rows]
    totals = [t.get("total", float("nan")) for _, t in stage_rows]
    for s in STAGES:
        vals = [t.get(s, 0.0) for _, t in stage_rows]
        note = ""
        if s == "chart":
            no_cache = statistics.median(t["chart_no_cache"] for _, t in stage_rows)
            note = f"   (with --no-cache: {no_cache:.3f}; both include OpenCV's first import (the footprint's rays))"
        print(f"  {s:<28} {statistics.median(vals):6.3f}{note}")
        if s == "trust":
            for part in TRUST_PARTS:
                print(f"    {part:<26} {statistics.median(t.get('trust.' + part, 0.0) for _, t in stage_rows):6.3f}")
            walk = [(t.get("trust.valley", 0.0) + t.get("trust.runner_up_seeds", 0.0)) / t["search"]
                    for _, t in stage_rows if t.get("search")]
            if walk:
                print(f"    (valley walk + runner-up seeds and scans) / search: {statistics.median(walk):.2f}")
    other = [t - sum(tt.get(s, 0.0) for s in STAGES) for t, (_, tt) in zip(totals, stage_rows)]
    print(f"  {'other, in correct()':<28} {statistics.median(other):6.3f}")
    print(f"  {'= correct()':<28} {statistics.median(totals):6.3f}")
    rest = [w - t for w, t in zip(walls, totals)]
    print(f"  {'start-up, imports, output':<28} {statistics.median(rest):6.3f}")
    print(f"  {'= the process':<28} {statistics.median(walls):6.3f}")

def batch_resume(photos, repeats: int, env: dict, tmp: Path) -> None:
    """A batch's first run (-j 1, no recording) against the resume of the finished batch."""
    folder = tmp / "flight"
    folder.mkdir()
    for sp, _cell in photos:
        shutil.copy(sp.path, folder / Path(sp.path).name)
    shore = photos[0][0].shore_height_m
    first, resume = [], []
    for i in range(repeats):
        out = tmp / f"batch{i}"
        cmd = [SHOREVIZ, "batch", str(folder), "--charts", str(ENC), "--out", str(out), "--shore-height",
               str(shore), "--no-recording"]
        first.append(wall(cmd, env))
        resume.append(wall(cmd, env))
    mf, mr = statistics.median(first), statistics.median(resume)
    print(f"shoreviz batch of {len(photos)} photos: first run {mf:.2f} s, resume of the finished batch {mr:.2f} s "
          f"= {100 * mr / mf:.1f}% (median of {repeats} first runs, each followed by its resume)")

if __name__ == "__main__":
    main()
