"""Harbour scenes: piers and breakwaters charted as lines, boats alongside (issue #7).

    python benchmarks/bench_harbour.py [--per-chart 12] [--seed 7] [--no-boats]
        [--structures two-sided|centre] [--no-widths]

Simulated 5472 x 3648 photos (the paper's camera) over the two shared charts, each view
holding at least two line-charted structures standing out into the water (piers,
breakwaters, groins) drawn at realistic widths (1.5-10 m by CATSLC, not the matcher's
nominal widths), 80-120 m above the water, INS errors up to 2 deg yaw and 1 deg
pitch/roll, clutter on, boats moored 0.3-1.5 m alongside piers and quays (unless
--no-boats). Prints the success rate (every angle within 0.05 deg), RMSE and max error of
each angle, and for the structures wholly in view the width error of the width used
(|estimated - true|, whatever its source) and the share within 0.5 m.
--structures centre matches the charted lines (the paper); --no-widths keeps nominal widths.
"""

from __future__ import annotations

import argparse
import collections
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shoreviz.drone.pipeline import CorrectParams, correct
from shoreviz.drone.structures import WidthParams
from shoreviz.geo.frames import wrap_deg
from shoreviz.synthetic import RenderParams, pick_views, simulate_chart_views, structures_in_view

ROOT = Path(__file__).resolve().parents[1]
ENC = ROOT.parent / "shared" / "data" / "enc"
TOL_DEG = 0.05
WIDTH_TOL_M = 0.5


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-chart", type=int, default=12)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--no-boats", action="store_true")
    ap.add_argument("--structures", default="two-sided", choices=("two-sided", "centre"))
    ap.add_argument("--no-widths", action="store_true", help="keep nominal widths (no estimate from the photo)")
    ap.add_argument("--verbose", "-v", action="store_true")
    a = ap.parse_args(argv)
    cells = sorted(ENC.glob("*/*.000"))
    if not cells:
        sys.exit(f"no shared charts under {ENC}")
    render = RenderParams(boats_alongside=not a.no_boats)
    params = CorrectParams(shore_height_m=0.0, structures=a.structures,
                           widths=WidthParams(estimate=not a.no_widths))
    errors, width_err, sources, times = [], [], collections.Counter(), []
    with tempfile.TemporaryDirectory(prefix="shoreviz-harbour-") as tmp:
        for j, cell in enumerate(cells):
            poses = pick_views(cell, a.per_chart, seed=a.seed + 97 * j, min_structures=2)
            for sp, scene in simulate_chart_views(cell, poses, tmp, seed=a.seed + 1000 * j, params=render):
                t0 = time.perf_counter()
                r = correct(sp.path, cell, params)
                times.append(time.perf_counter() - t0)
                e = np.full(3, np.nan)
                if r.corrected_deg is not None:
                    e = np.array(r.corrected_deg) - np.array(sp.truth.angles())
                    e[0] = float(wrap_deg(e[0]))
                errors.append(e)
                truth = structures_in_view(scene, sp.truth)
                n_whole = 0
                for w in r.structures:  # every part of a feature (same LNAM, same true width)
                    w_true, whole = truth.get(w.name, (None, False))
                    if whole:
                        n_whole += 1
                        width_err.append(abs(w.width_m - w_true))
                        sources[w.source] += 1
                if a.verbose:
                    print(f"{Path(sp.path).name}: {r.status} err {np.array2string(e, precision=4)} "
                          f"{n_whole} structures wholly in view"
                          + (f"; warnings {', '.join(w.code for w in r.warnings)}" if r.warnings else ""), flush=True)
    errors = np.abs(np.array(errors))
    good = np.all(errors < TOL_DEG, axis=1)
    print(f"harbour scenes: {len(errors)} ({a.per_chart} asked per chart, {len(cells)} charts); boats alongside "
          f"{'off' if a.no_boats else 'on'}; structures {a.structures}; widths "
          f"{'nominal' if a.no_widths else 'estimated'}")
    print(f"success (all angles within {TOL_DEG} deg): {good.sum()}/{len(good)} = {100 * good.mean():.1f}%")
    if good.any():
        rmse = np.sqrt(np.mean(errors[good] ** 2, axis=0))
        print("RMSE over successes (yaw, pitch, roll deg): " + ", ".join(f"{x:.4f}" for x in rmse))
    print("max error (yaw, pitch, roll deg): " + ", ".join(f"{x:.4f}" for x in np.nanmax(errors, axis=0)))
    if width_err:
        we = np.array(width_err)
        print(f"structures wholly in view: {len(we)}; width used within {WIDTH_TOL_M} m of the truth: "
              f"{np.sum(we <= WIDTH_TOL_M)}/{len(we)} = {100 * np.mean(we <= WIDTH_TOL_M):.1f}%; median error "
              f"{np.median(we):.3f} m, max {we.max():.2f} m; sources {dict(sources)}")
    print(f"correct() median {np.median(times):.2f} s per photo")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
