"""A whole flight, as the paper's section 3.2: batch, reference angles, accuracy (Table 3).

    python examples/flight.py [--per-chart 2] [--jobs 2]

1. Simulates a small flight: --per-chart photos over each of the two shared NOAA cells
   (20 MP, the paper's camera, INS errors up to 2 deg yaw and 1 deg pitch/roll).
2. `shoreviz batch`: corrects every photo against the folder of charts (each photo finds its
   cell), one result JSON and one recording per photo, a summary.
3. `shoreviz reference` (the first photo; the others through the same library function):
   the reference angles of each photo, the paper's way (eq. 21-22): from
   a surveyed point on the optical axis and a reference yaw. Here the "survey" is the true
   pose: the point where the true optical axis meets the water, and the true yaw.
4. `shoreviz evaluate`: the source (metadata) and corrected angles against the references,
   Table 3, with a recording of the per-photo differences.
The CLI runs as `python -m shoreviz` subprocesses, exactly as a user would type it.
"""

from __future__ import annotations

import argparse
import multiprocessing
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from _common import ENC, RECORDINGS, ROOT, need

from shoreviz.drone.reference import parse_point, reference_for_photo, update_reference_csv
from shoreviz.geo.frames import LocalFrame, camera_from_enu
from shoreviz.synthetic import pick_views, simulate_flight_photo


def shoreviz(*args: str) -> str:
    """Run one shoreviz command; its output, or exit with its error."""
    cmd = [sys.executable, "-m", "shoreviz", *args]
    print("$ shoreviz " + " ".join(args), flush=True)
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
    if p.returncode not in (0, 3):  # 3: some photo did not get a correction (reported in the summary)
        sys.exit(f"error: shoreviz {args[0]} failed ({p.returncode}): {p.stderr.strip().splitlines()[-1:]}")
    return p.stdout


def axis_point(pose) -> str:
    """LAT,LON,H where the true optical axis meets the water (height 0): the surveyed photopoint."""
    frame = LocalFrame(pose.lat_deg, pose.lon_deg, pose.alt_m, "geodetic")
    axis = camera_from_enu(*pose.angles())[2]  # the optical axis in ENU
    p = axis * (-pose.alt_m / axis[2])
    lat, lon, h = frame.geodetic_from_enu(p[None, :])
    return f"{lat[0]:.9f},{lon[0]:.9f},{h[0]:.4f}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-chart", type=int, default=2)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=6)
    ap.add_argument("--out", type=Path, default=RECORDINGS / "flight", help="folder for the photos and results")
    ap.add_argument("--recording", type=Path, default=RECORDINGS / "flight_evaluation.rrd")
    args = ap.parse_args()
    charts = [need(ENC / "US5MD1MC" / "US5MD1MC.000"), need(ENC / "US5WA22M" / "US5WA22M.000")]
    out = args.out  # a second run resumes: the batch skips photos whose results are there
    photos = out / "photos"
    photos.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    steps: dict[str, float] = {}
    # 1. the flight: true poses over both cells, photos with INS errors
    rng = np.random.default_rng(args.seed)
    work = []
    for k, chart in enumerate(charts):
        for i, pose in enumerate(pick_views(chart, args.per_chart, seed=args.seed * 10 + k + 1)):
            err = (rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-1, 1))
            work.append((chart, pose, err, photos / f"{chart.stem}_{i:02d}.jpg", args.seed + 100 * k + i))
    todo = [w for w in work if not w[3].exists()]  # a second run reuses the photos (same seeds, same poses)
    if todo:
        with ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
            list(pool.map(simulate_flight_photo, todo))
    print(f"simulated {len(todo)} photos in {photos} ({len(work) - len(todo)} there from an earlier run)")
    steps["simulation"] = time.perf_counter() - t0

    # 2. batch: every photo against the folder of charts
    print(shoreviz("batch", str(photos), "--charts", str(ENC), "--out", str(out / "batch"), "--shore-height", "0",
                   "--jobs", str(args.jobs)))
    steps["batch"] = time.perf_counter() - t0 - sum(steps.values())

    # 3. the reference angles, one photo at a time, into one CSV: the first photo with the
    # command, the others with the library function the command calls (no interpreter start-up)
    refs = out / "refs.csv"
    refs.unlink(missing_ok=True)
    for k, (_, pose, _, path, _) in enumerate(work):
        if k == 0:
            shoreviz("reference", str(path), "--center-point", axis_point(pose), "--yaw-ref", f"{pose.yaw_deg:.9f}",
                     "--csv", str(refs))
        else:
            ref = reference_for_photo(path, parse_point(axis_point(pose), "--center-point"), pose.yaw_deg)
            update_reference_csv(refs, ref)
    print(f"reference angles of {len(work)} photos in {refs}\n")
    steps["reference"] = time.perf_counter() - t0 - sum(steps.values())

    # 4. Table 3
    rec = args.recording
    print(shoreviz("evaluate", str(out / "batch"), "--reference", str(refs), "--recording", str(rec)))
    steps["evaluate"] = time.perf_counter() - t0 - sum(steps.values())
    print(f"{time.perf_counter() - t0:.0f} s in all: " + ", ".join(f"{k} {v:.0f} s" for k, v in steps.items()) + "\n")
    print(f"""what to look at:
- the table above is the paper's Table 3: |d| min and max, mean and std of d = angle - reference,
  for the metadata angles (source) and the corrected ones, over the photos with status ok;
- {out / 'batch' / 'summary.csv'}: one row per photo (status, chart, corrections);
- shoreviz view {out / 'batch' / 'recordings'}/<photo>.rrd: any photo's match, iteration by iteration;
- shoreviz view {rec}: the per-photo differences (differences/source/*, differences/corrected/*)
  and the `evaluation` table.""")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
