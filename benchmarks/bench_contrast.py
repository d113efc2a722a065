"""Photos the renderer makes harder than its defaults: lower land/water contrast, more blur, more
noise, a lower JPEG quality. Counts right and wrong answers per status.

    python benchmarks/bench_contrast.py [--photos 20] [--seed 700] [--land 95,115] [--water 70,90]
                                        [--noise 8] [--blur 1.5] [--jpeg 75] [--no-fallback]

Photos as bench_correct's (5472 x 3648, the paper's camera, over the shared NOAA cells, clutter
on, INS errors up to 2 deg yaw and 1 deg pitch/roll), rendered with the given grey ranges of land
and water (the renderer's defaults: land 150-185, water 45-75), noise sigma, Gaussian blur sigma
(px; default 0.6) and JPEG quality (default 92). A right answer is within 0.05 deg on every angle.
``--no-fallback``: the paper's fixed Canny thresholds only (EdgeParams.fallback_percentile None),
to see what the second try with thresholds adapted to the photo changes.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_correct import photos, run  # noqa: E402

from shoreviz.drone.pipeline import CorrectParams  # noqa: E402
from shoreviz.synthetic import RenderParams  # noqa: E402

TOL = 0.05


def _pair(text: str) -> tuple[float, float]:
    lo, hi = (float(x) for x in text.split(","))
    return lo, hi


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--photos", type=int, default=20)
    ap.add_argument("--seed", type=int, default=700)
    ap.add_argument("--land", type=_pair, default=(95.0, 115.0), help="land grey range LO,HI")
    ap.add_argument("--water", type=_pair, default=(70.0, 90.0), help="water grey range LO,HI")
    ap.add_argument("--noise", type=float, default=4.0)
    ap.add_argument("--blur", type=float, default=0.6)
    ap.add_argument("--jpeg", type=int, default=92)
    ap.add_argument("--no-fallback", action="store_true", help="the fixed Canny thresholds only")
    a = ap.parse_args(argv)
    render = RenderParams(land_grey=a.land, water_grey=a.water, noise_sigma=a.noise, blur_sigma_px=a.blur,
                          jpeg_quality=a.jpeg)
    params = CorrectParams(shore_height_m=0.0)
    if a.no_fallback:
        params = dataclasses.replace(params, edges=dataclasses.replace(params.edges, fallback_percentile=None))
    counts: dict[str, list[int]] = {}
    adapted = 0
    print(f"{'photo':<18}{'status':<12}{'max |error|':>12}  note")
    with tempfile.TemporaryDirectory(prefix="bench-contrast-") as tmp:
        for sp, chart in photos(Path(tmp), a.photos, a.seed, render=render):
            r, _, e = run(sp, chart, params)
            err = float(np.nanmax(np.abs(e))) if np.isfinite(e).any() else float("nan")
            right = bool(err <= TOL)
            counts.setdefault(str(r.status), [0, 0])[0 if right else 1] += 1
            note = []
            if any(w.code == "edges_adapted" for w in r.warnings):
                adapted += 1
                note.append("edges adapted")
            if r.status == "ok" and not right:
                note.append("WRONG OK")
            print(f"{Path(sp.path).name:<18}{str(r.status):<12}{err:>12.4f}  {', '.join(note)}", flush=True)
    total = sum(sum(v) for v in counts.values())
    print(f"\n{total} photos (land {a.land[0]:g}-{a.land[1]:g}, water {a.water[0]:g}-{a.water[1]:g}, "
          f"noise {a.noise:g}, blur {a.blur:g} px, JPEG {a.jpeg}; fallback {'off' if a.no_fallback else 'on'}): "
          + ", ".join(f"{k} {v[0]} right / {v[1]} wrong" for k, v in sorted(counts.items()))
          + f"; edges adapted on {adapted}; wrong ok: {counts.get('ok', [0, 0])[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
