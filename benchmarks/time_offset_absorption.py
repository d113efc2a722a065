"""How much of a camera-GNSS time offset survives a GNSS-only similarity georegistration?

    python benchmarks/time_offset_absorption.py /tmp/brighton_at

Reads the georegistered model and ``positions.json`` written by ``triangulate_brighton.py`` into
OUT, puts an exact time offset dt into synthetic GNSS centres (the AT centres + v dt, v from the
AT centres over the capture times), fits the similarity to them as the benchmark does, and
reports the dt that the velocity regression of :mod:`shoreviz.positions.compare` then recovers.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from triangulate_brighton import umeyama  # noqa: E402

from shoreviz.geo.frames import geodetic_from_ecef  # noqa: E402
from shoreviz.positions.compare import _velocities_from_centres, estimate_time_offset  # noqa: E402
from shoreviz.positions.exterior import enu_from_ecef, read_exterior  # noqa: E402


def main() -> int:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/brighton_at")
    js = json.loads((out / "positions.json").read_text())
    model = read_exterior(out / "model", "colmap", "EPSG:4978").by_name()
    names = [p["photo"] for p in js["photos"]]
    t = np.array([p["time_s"] for p in js["photos"]])
    c = np.array([model[n].ecef_m for n in names])
    o = c.mean(axis=0)
    lat, lon, _ = geodetic_from_ecef(o.reshape(1, 3))
    enu = enu_from_ecef(float(np.ravel(lat)[0]), float(np.ravel(lon)[0]))
    c_enu = (c - o) @ enu.T
    v = _velocities_from_centres(t, c_enu, None)
    ok = np.all(np.isfinite(v), axis=1)
    for dt in (0.2, 0.5):
        g = c_enu.copy()
        g[ok] += v[ok] * dt  # GNSS = AT + v dt (the photos with a velocity)
        s, r, tr = umeyama(c_enu, g)  # the GNSS-only georegistration
        d = g - (s * c_enu @ r.T + tr)  # GNSS - georegistered AT
        to = estimate_time_offset(d[:, :2], v[:, :2])
        assert to is not None
        shift = np.sqrt(np.mean(np.sum((v[ok] * dt) ** 2, axis=1)))
        left = np.sqrt(np.mean(np.sum(d**2, axis=1)))
        print(f"true dt {dt * 1000:.0f} ms: {to.offset_ms:.0f} ms recovered after the similarity "
              f"({to.offset_ms / dt / 10:.0f}%); rms of v dt {shift:.3f} m, rms left after the fit {left:.3f} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
