"""A simulated flight to try `shoreviz batch` and `shoreviz evaluate` on, with its true angles.

    python benchmarks/simulate_flight.py OUT [--per-chart 6] [--jobs 2] [--seed 6]
    shoreviz batch OUT/photos --charts ../shared/data/enc --out OUT/batch --shore-height 0
    shoreviz evaluate OUT/batch --reference OUT/refs.csv

Photos: the simulator's defaults (5472 x 3648, the paper's camera, distorted, clutter on),
80-120 m above the water, INS errors up to 2 deg yaw and 1 deg pitch/roll, ``--per-chart``
views over each of the two shared charts. ``OUT/refs.csv`` holds the true angles in the
reference CSV format, so that evaluate reports the true errors.
"""

from __future__ import annotations

import argparse
import csv
import io
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from shoreviz.io import atomic_write_bytes
from shoreviz.synthetic import pick_views, simulate_flight_photo

ENC = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "enc"
CHARTS = (ENC / "US5MD1MC" / "US5MD1MC.000", ENC / "US5WA22M" / "US5WA22M.000")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--per-chart", type=int, default=6)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=6)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    work = []
    for k, chart in enumerate(CHARTS):
        for i, pose in enumerate(pick_views(chart, a.per_chart, seed=a.seed * 10 + k + 1)):
            err = (rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-1, 1))
            work.append((chart, pose, err, a.out / "photos" / f"{chart.stem}_{i:02d}.jpg", a.seed + 100 * k + i))
    with ProcessPoolExecutor(a.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        truths = list(pool.map(simulate_flight_photo, work))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(("photo", "yaw_deg", "pitch_deg", "roll_deg"))
    w.writerows((job[3].name, *map(repr, angles)) for job, angles in zip(work, truths))
    atomic_write_bytes(a.out / "refs.csv", buf.getvalue().encode())
    print(f"{len(work)} photos in {a.out / 'photos'}, true angles in {a.out / 'refs.csv'}")


if __name__ == "__main__":
    main()
