"""What the trust decision costs against the search, on typical simulated photos (issue 20).

    python benchmarks/bench_trust.py [--photos 6] [--seed 3] [--repeats 3] [--keep DIR]

Photos as bench_correct's (5472 x 3648, the paper's camera, over the shared NOAA cells, clutter
on). Each photo is corrected ``--repeats`` times in this process (after one warm-up run); per
photo the median of each stage is taken: the search, the trust decision and its parts (the
valley walk, the runner-up seeds: level candidates and 1-D scans, the runner-up descents).
Prints per photo and the median over the photos of trust / search and (valley + seeds) / search.

``--clock cpu`` (the default) times every stage in CPU seconds of this process (time.process_time
in place of time.perf_counter, all threads counted): on a machine shared with other jobs the wall
clock measures the others too. ``--clock wall`` for the wall clock. BLAS runs on one thread within
``correct()``, as in ``shoreviz`` itself (:func:`shoreviz.matcher.threads.blas_on_one_thread`;
OPENBLAS_NUM_THREADS set by the user wins).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_correct import photos  # noqa: E402

from shoreviz.drone.pipeline import CorrectParams, correct  # noqa: E402

PARTS = ("valley", "runner_up_seeds", "runner_up_descents")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--photos", type=int, default=6)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--keep", type=Path, default=None, help="render the photos here")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    a = ap.parse_args(argv)
    if a.clock == "cpu":
        time.perf_counter = time.process_time  # type: ignore[assignment]  # every stage timer of shoreviz
    tmp = None
    folder = a.keep
    if folder is None:
        tmp = tempfile.TemporaryDirectory(prefix="bench-trust-")
        folder = Path(tmp.name)
    folder.mkdir(parents=True, exist_ok=True)
    params = CorrectParams(shore_height_m=0.0)
    print(f"{'photo':<16}{'status':<12}{'search':>8}{'trust':>8}{'valley':>8}{'seeds':>8}{'descents':>9}"
          f"{'trust/search':>13}{'(v+s)/search':>13}")
    ratios, cheap = [], []
    for sp, chart in photos(folder, a.photos, a.seed):
        correct(sp.path, chart, params)  # warm-up
        runs = [correct(sp.path, chart, params) for _ in range(a.repeats)]
        r = runs[-1]
        if r.trust is None:
            print(f"{Path(sp.path).name:<16}{r.status:<12} no trust decision")
            continue
        med = {k: statistics.median(x.timings_s.get(k, 0.0) for x in runs) for k in ("search", "trust")}
        parts = [getattr(x.trust, "timings_s", {}) for x in runs if x.trust]  # (not measured before issue 20)
        med.update({k: statistics.median(p.get(k, float("nan")) for p in parts) for k in PARTS})
        ratio = med["trust"] / med["search"]
        vs = (med["valley"] + med["runner_up_seeds"]) / med["search"]
        ratios.append(ratio)
        cheap.append(vs)
        print(f"{Path(sp.path).name:<16}{r.status:<12}{med['search']:>8.3f}{med['trust']:>8.3f}{med['valley']:>8.3f}"
              f"{med['runner_up_seeds']:>8.3f}{med['runner_up_descents']:>9.3f}{ratio:>13.2f}{vs:>13.2f}", flush=True)
    if ratios:
        print(f"median over {len(ratios)} photos: trust / search {statistics.median(ratios):.2f}; "
              f"(valley walk + runner-up seeds and scans) / search {statistics.median(cheap):.2f}")
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
