"""The sea horizon on the real frames (issue 23): sharp or not, and the tilt and swing it gives.

    python benchmarks/real_horizon.py [--seeds 5] [--sites tower,narrabeen,duck]

Each frame of ``../shared/data/real/`` starts from its GCP truth turned by a gimbal-like error
(azimuth +-2, tilt +-2, swing +-1 deg; see benchmarks/real_photos.py), and
``shoreviz.matcher.horizon.fit_horizon`` looks for the horizon near the line predicted there
(k = 0.13, the water at the shoreline's height). Printed per run: whether the boundary found is
a sharp horizon (contrast, slope, one level line) and, where it is, the tilt and swing of the
answer against the truth about the camera's axes. Then per site: runs, sharp, and the largest
tilt / swing error of the sharp ones. At Narrabeen the visible line is a haze edge: it must never
be sharp.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
import real_photos as rp

from shoreviz.cameras import FrameCamera
from shoreviz.geo.frames import camera_from_enu
from shoreviz.matcher.edges import decode_photo
from shoreviz.matcher.horizon import fit_horizon, tilt_swing_between
from shoreviz.sources.camera_files import read_camera_file


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--sites", default="tower,narrabeen,duck")
    a = ap.parse_args(argv)
    if not rp.REAL.exists():
        sys.exit(f"no real frames under {rp.REAL}")
    per_site: dict[str, list] = {}
    for fr in rp.frames(set(a.sites.split(",")), None):
        grey = decode_photo(fr.photo)
        cam = FrameCamera(**read_camera_file(fr.camera, (grey.shape[1], grey.shape[0])))
        truth = camera_from_enu(*fr.truth_deg)
        for seed in range(a.seeds):
            rng = np.random.default_rng(1000 * seed + rp.zlib.crc32(fr.photo.name.encode()) % 1000)
            start = camera_from_enu(*rp.gimbal_error_start(fr.truth_deg, rng))
            fit = fit_horizon(grey, cam, start, fr.alt_m - fr.shore_height_m, cam.fx_px * math.pi / 180)
            s0 = tilt_swing_between(start, truth)
            if fit is None:
                row = (False, None)
                print(f"{fr.site:9s} {fr.photo.name:26s} s{seed} no horizon in view")
            else:
                d = tilt_swing_between(fit.rotation, truth)
                row = (fit.sharp, d)
                print(f"{fr.site:9s} {fr.photo.name:26s} s{seed} {'sharp' if fit.sharp else 'not sharp':9s} "
                      f"start tilt {s0[0]:+.2f} swing {s0[1]:+.2f} -> tilt {d[0]:+.3f} swing {d[1]:+.3f} deg"
                      f"  (contrast {fit.contrast:.3f}, slope {fit.gradient_per_deg:.0f}, IQR "
                      f"{fit.residual_iqr_deg:.3f}) {fit.reason}")
            per_site.setdefault(fr.site, []).append(row)
    for site, rows in per_site.items():
        sharp = [d for s, d in rows if s]
        worst = (f"; largest |tilt| {max(abs(d[0]) for d in sharp):.3f}, |swing| {max(abs(d[1]) for d in sharp):.3f} "
                 f"deg, median |tilt| {np.median([abs(d[0]) for d in sharp]):.3f}" if sharp else "")
        print(f"{site}: {len(rows)} runs, {len(sharp)} sharp{worst}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
